#!/bin/bash
# crwall assembles tile images into the wall image. Synthetic tiles (every pixel says where
# it is and in which frame) are written by a small PNG writer here, so the expected wall is
# known exactly:
#  - --tiles SPEC, --frame N and --last (the highest frame) give the reference wall;
#  - --mural larger than the tiles leaves black where no tile is;
#  - --config takes the tiles, frame_dir and frame_prefix from a configuration file;
#  - a missing tile image and a wrongly sized one are errors naming the file (exit 1);
#  - bad arguments exit 2.
source "$(dirname "$0")/lib.sh"
setup crwall
TESSERA_CRWALL=${TESSERA_CRWALL:-$TESSERA_BUILD_DIR/bin/crwall}
require_file "$TESSERA_CRWALL" "$TESSERA_IMGCMP"
require_cmd python3

# mkpng.py OUT W H OX OY FRAME: an RGB PNG whose pixel (x, y) is the colour of mural pixel
# (OX + x, OY + y) in frame FRAME; with OX < 0 the pixels are black where the mural has none.
cat >mkpng.py <<'PY'
import struct, sys, zlib
out, w, h, ox, oy, frame = sys.argv[1], *map(int, sys.argv[2:7])
def colour(x, y):
    return bytes(((x * 7 + frame * 50) % 256, (y * 5) % 256, (x + y + frame * 30) % 256))
rows = b"".join(b"\0" + b"".join(colour(ox + x, oy + y) for x in range(w)) for y in range(h))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
open(out, "wb").write(png)
PY
mkpng() { python3 mkpng.py "$@" || fail "mkpng.py $*"; }

# A 3x2 wall of uneven tiles: columns 40, 30, 50 wide; rows 20 and 25 high (120x45).
xs=(0 40 70) ws=(40 30 50) ys=(0 20) hs=(20 25)
spec=""
mkdir tiles
for frame in 0 1; do
  t=0
  for r in 0 1; do
    for c in 0 1 2; do
      mkpng "tiles/frame-tile$t-00000$frame.png" "${ws[$c]}" "${hs[$r]}" "${xs[$c]}" "${ys[$r]}" "$frame"
      [ "$frame" = 0 ] && spec+="${spec:+;}$t:${xs[$c]},${ys[$r]},${ws[$c]},${hs[$r]}"
      t=$((t + 1))
    done
  done
  mkpng "ref-$frame.png" 120 45 0 0 "$frame"
done
say "tiles: $spec"

run_ok() {
  local name=$1
  shift
  "$TESSERA_CRWALL" "$@" >"$name.out" 2>&1
  local rc=$?
  [ $rc = 0 ] || { soft_fail "crwall $* exited $rc"; show_tail "$name.out"; return 1; }
  cat "$name.out"
}

run_ok frame0 --tiles "$spec" --dir tiles --frame 0 --out wall-0.png &&
  same_image ref-0.png wall-0.png --diff diff-0.png
run_ok last --tiles "$spec" --dir tiles --last --out wall-last.png &&
  same_image ref-1.png wall-last.png --diff diff-last.png
grep -q "frame 1," last.out || soft_fail "--last did not take frame 1: $(cat last.out)"
# '/' separates tiles as well (the form tilesort is given).
run_ok slash --tiles "${spec//;//}" --dir tiles --frame 0 --out wall-slash.png &&
  same_image ref-0.png wall-slash.png

# A larger mural: the reference wall at the top left, black elsewhere.
run_ok mural --tiles "$spec" --mural 130x50 --dir tiles --frame 1 --out wall-mural.png
python3 - <<'PY' || soft_fail "--mural 130x50: the wall is not the tiles on black"
import zlib, struct
def read(path):
    data = open(path, "rb").read()
    w, h, depth, kind = struct.unpack(">IIBB", data[16:26])
    pos, idat = 8, b""
    while pos < len(data):
        n, = struct.unpack(">I", data[pos:pos + 4]); k = data[pos + 4:pos + 8]
        if k == b"IDAT": idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    raw, bpp = zlib.decompress(idat), {2: 3, 6: 4}[kind]
    rows, prev, i = [], bytearray(w * bpp), 0
    for _ in range(h):
        f, line = raw[i], bytearray(raw[i + 1:i + 1 + w * bpp]); i += 1 + w * bpp
        for x in range(len(line)):
            a = line[x - bpp] if x >= bpp else 0; b = prev[x]; c = prev[x - bpp] if x >= bpp else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line); prev = line
    return w, h, bpp, rows
w, h, bpp, wall = read("wall-mural.png")
rw, rh, rbpp, ref = read("ref-1.png")
assert (w, h) == (130, 50), (w, h)
for y in range(h):
    for x in range(w):
        got = tuple(wall[y][x * bpp:x * bpp + 3])
        want = tuple(ref[y][x * rbpp:x * rbpp + 3]) if x < rw and y < rh else (0, 0, 0)
        assert got == want, (x, y, got, want)
PY

# From a configuration: tiles from [mural], frames from the servers' frame_dir and prefix.
mkdir cfg
for f in tiles/frame-tile*-000001.png; do cp "$f" "cfg/shot-$(basename "${f#tiles/frame-}")"; done
{
  echo 'server = ['
  for t in 0 1 2 3 4 5; do echo "  { name = \"t$t\", frame_dir = \"$PWD/cfg\", frame_prefix = \"shot\" },"; done
  echo ']'
  echo '[mural]'
  echo 'tiles = ['
  t=0
  for r in 0 1; do
    for c in 0 1 2; do
      echo "  { server = \"t$t\", x = ${xs[$c]}, y = ${ys[$r]}, width = ${ws[$c]}, height = ${hs[$r]} },"
      t=$((t + 1))
    done
  done
  echo ']'
} >wall.toml
run_ok config --config wall.toml --last --out wall-config.png &&
  same_image ref-1.png wall-config.png --diff diff-config.png

# expect_error NAME RC WORD... -- ARGS: crwall fails with RC and says every WORD.
expect_error() {
  local name=$1 want=$2 words=() w rc
  shift 2
  while [ "$1" != -- ]; do
    words+=("$1")
    shift
  done
  shift
  "$TESSERA_CRWALL" "$@" >"$name.out" 2>&1
  rc=$?
  echo "$name: exit $rc: $(head -c 300 "$name.out" | head -2)"
  [ $rc = "$want" ] || soft_fail "$name: crwall exited $rc, expected $want"
  for w in "${words[@]}"; do
    grep -qF -- "$w" "$name.out" || soft_fail "$name: the message does not say '$w'"
  done
}

rm tiles/frame-tile4-000000.png
expect_error missing 1 "tiles/frame-tile4-000000.png" -- --tiles "$spec" --dir tiles --frame 0 --out x.png
# The last frame is the highest any tile has; a tile without it is missing, by name.
rm tiles/frame-tile2-000001.png
expect_error missing-last 1 "tiles/frame-tile2-000001.png" -- --tiles "$spec" --dir tiles --last --out x.png
mkpng tiles/frame-tile4-000000.png 41 20 0 0 0
expect_error wrong-size 1 "tiles/frame-tile4-000000.png" "41x20" "30x25" -- \
  --tiles "$spec" --dir tiles --frame 0 --out x.png
expect_error no-frames 1 "no tile images in" -- --tiles "$spec" --dir nothing --last --out x.png
expect_error bad-spec 2 "'1:0,0,10' is not S:X,Y,W,H" -- --tiles "0:0,0,5,5;1:0,0,10" --dir tiles --last --out x.png
expect_error small-mural 2 "smaller than the tiles" -- --tiles "$spec" --mural 100x45 --dir tiles --last --out x.png
expect_error no-frame 2 "--frame N or --last" -- --tiles "$spec" --dir tiles --out x.png
expect_error both 2 "either --config or --tiles" -- --tiles "$spec" --config wall.toml --last --out x.png
printf 'server = []\nbogus = 1\n' >bad.toml
expect_error bad-config 2 "bad.toml:2: bogus = 1: unknown key" -- --config bad.toml --last --out x.png
finish
