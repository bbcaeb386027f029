#!/usr/bin/python3
"""Converts an X Window Dump (xwd output) to PNG; PIL cannot read XWD and ImageMagick is not
among the dependencies. Handles the TrueColor/DirectColor dumps that Xvfb gives."""

import argparse
import struct
import sys

from PIL import Image

HEADER_FIELDS = (
    "header_size file_version pixmap_format pixmap_depth pixmap_width pixmap_height xoffset "
    "byte_order bitmap_unit bitmap_bit_order bitmap_pad bits_per_pixel bytes_per_line "
    "visual_class red_mask green_mask blue_mask bits_per_rgb colormap_entries ncolors "
    "window_width window_height window_x window_y window_bdrwidth"
).split()
ZPIXMAP, LSB_FIRST, XWD_COLOR_SIZE = 2, 0, 12


def shift_of(mask):
    return (mask & -mask).bit_length() - 1


def convert(data):
    # xwd writes its header big-endian whatever the machine; only the pixels follow byte_order.
    h = dict(zip(HEADER_FIELDS, struct.unpack_from(">25I", data)))
    if h["file_version"] != 7 or h["pixmap_format"] != ZPIXMAP:
        raise ValueError("not a version-7 ZPixmap XWD file")
    bpp, width, height, stride = (h[k] for k in
                                  ("bits_per_pixel", "pixmap_width", "pixmap_height",
                                   "bytes_per_line"))
    if bpp not in (24, 32):
        raise ValueError(f"{bpp} bits per pixel is not supported")
    start = h["header_size"] + h["ncolors"] * XWD_COLOR_SIZE
    pixels = data[start:start + stride * height]
    if len(pixels) < stride * height:
        raise ValueError("XWD file is truncated")
    masks = (h["red_mask"], h["green_mask"], h["blue_mask"])
    # The common layout goes through PIL's C unpacker; any other mask order takes the slow path.
    if masks == (0xFF0000, 0xFF00, 0xFF) and h["byte_order"] == LSB_FIRST:
        raw = "BGRX" if bpp == 32 else "BGR"
        return Image.frombuffer("RGB", (width, height), pixels, "raw", raw, stride, 1)
    order = "little" if h["byte_order"] == LSB_FIRST else "big"
    step = bpp // 8
    shifts = [shift_of(m) for m in masks]
    out = bytearray()
    for y in range(height):
        row = pixels[y * stride:y * stride + width * step]
        for x in range(0, len(row), step):
            p = int.from_bytes(row[x:x + step], order)
            out += bytes(((p & m) >> s) & 0xFF for m, s in zip(masks, shifts))
    return Image.frombytes("RGB", (width, height), bytes(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("xwd")
    ap.add_argument("png")
    ap.add_argument("--crop", metavar="X,Y,W,H", help="keep only this rectangle")
    args = ap.parse_args()
    with open(args.xwd, "rb") as f:
        image = convert(f.read())
    if args.crop:
        x, y, w, h = (int(v) for v in args.crop.split(","))
        image = image.crop((x, y, x + w, y + h))
    image.save(args.png)
    print(f"{args.png}: {image.width}x{image.height}")


if __name__ == "__main__":
    try:
        main()
    except (OSError, ValueError) as e:
        sys.exit(f"xwd2png: {e}")
