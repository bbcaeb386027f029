#!/usr/bin/python3
"""Makes the fuzz targets' seed corpora (tests/fuzz/corpus/TARGET/) from recordings of the
test programs (pack.server=file://..., see README) and from the wire format itself
(docs/wire-format.md). Kept small: a recording's COMMANDS payloads are cut into pieces of at
most --max-piece bytes at command boundaries, and only --per-recording pieces are kept.

  tests/fuzz/make_corpus.py --out tests/fuzz/corpus REC.tsr...
"""

import argparse
import hashlib
import os
import struct
import sys

MAGIC = 0x41525354
HELLO, CHALLENGE, AUTH, WELCOME, REFUSED, COMMANDS, REPLY, ERROR, BYE = range(1, 10)


def header(mtype, payload, seq, flags=0, raw=None):
    return struct.pack("<IHHIIQQ", MAGIC, 1, mtype, flags, len(payload) if raw is None else raw,
                       len(payload), seq)


def messages(path):
    data = open(path, "rb").read()
    if data[:8] != b"TSRAREC1":
        raise SystemExit(f"{path}: not a recording")
    at = 16
    while at + 32 <= len(data):
        _, _, mtype, flags, _, length, _ = struct.unpack_from("<IHHIIQQ", data, at)
        payload = data[at + 32:at + 32 + length]
        yield mtype, flags, payload
        at += 32 + length


def commands(payload):
    """The commands of a COMMANDS payload: (start, end) of each."""
    at = 0
    while at + 8 <= len(payload):
        _, length = struct.unpack_from("<II", payload, at)
        if length < 8 or at + length > len(payload):
            return
        yield at, at + length
        at += length


def pieces(payload, max_piece):
    start = None
    end = 0
    for s, e in commands(payload):
        if start is None:
            start = s
        if e - start > max_piece:
            if end > start:
                yield payload[start:end]
            start = s
        end = e
    if start is not None and end > start:
        yield payload[start:end]


def write(out, target, blob):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    name = hashlib.sha1(blob).hexdigest()[:16]
    with open(os.path.join(d, name), "wb") as f:
        f.write(blob)


def welcome():
    def entry(key, b):
        return struct.pack("<II", key, len(b)) + b
    limits = struct.pack("<I", 2) + struct.pack("<Ii", 0x0D33, 16384) + struct.pack("<Ii", 0x0D32, 8)
    return (entry(1, b"Mesa") + entry(2, b"llvmpipe") + entry(3, b"4.5 (Compatibility Profile)") +
            entry(4, b"4.50") + entry(5, b"GL_ARB_multitexture GL_EXT_texture3D") +
            entry(6, limits) + entry(7, struct.pack("<I", 0)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--max-piece", type=int, default=4096)
    ap.add_argument("--per-recording", type=int, default=40)
    ap.add_argument("recordings", nargs="*")
    a = ap.parse_args()

    for rec in a.recordings:
        kept = 0
        stream = b""
        seq = 0
        for mtype, flags, payload in messages(rec):
            if mtype != COMMANDS or flags:
                continue
            if len(stream) < 16384:
                seq += 1
                stream += header(COMMANDS, payload[:8192], seq)
            for p in pieces(payload, a.max_piece):
                if kept < a.per_recording:
                    write(a.out, "fuzz_unpacker_render", p)
                    write(a.out, "fuzz_unpacker_null", p)
                    kept += 1
        write(a.out, "fuzz_framing", stream)

    # A few COMMANDS payloads by hand (docs/wire-format.md, "Command buffers"), gliv's
    # GL_SELECT picking among them, for when no recording is given.
    ops = {}
    for line in open(os.path.join(os.path.dirname(__file__), "..", "..", "dispatch", "spec",
                                  "opcodes.txt")):
        f = line.split()
        if len(f) == 2 and f[0].isdigit():
            ops[f[1]] = int(f[0])

    def cmd(name, *cells, sync=False):
        body = struct.pack("<Q", 7) if sync else b""
        for c in cells:
            body += struct.pack("<f", c) if isinstance(c, float) else struct.pack("<I", c)
        body += bytes(-(8 + len(body)) % 8)
        return struct.pack("<II", ops[name], 8 + len(body)) + body

    tri = (cmd("glBegin", 4) + cmd("glColor3f", 1.0, 0.5, 0.0) + cmd("glVertex3f", -1.0, -1.0, 0.0) +
           cmd("glVertex3f", 1.0, -1.0, 0.0) + cmd("glVertex3f", 0.0, 1.0, 0.0) + cmd("glEnd"))
    for p in [cmd("glClearColor", 0.2, 0.3, 0.4, 1.0) + cmd("glClear", 0x4000) +
              cmd("crSwapBuffers", 1, 0),
              tri + cmd("glFinish", sync=True),
              cmd("glSelectBuffer", 4, sync=True) + cmd("glRenderMode", 0x1C02, sync=True) + tri +
              cmd("glRenderMode", 0x1C00, sync=True) + cmd("glGetIntegerv", 0x0BA2, sync=True)]:
        write(a.out, "fuzz_unpacker_render", p)
        write(a.out, "fuzz_unpacker_null", p)

    # Handshakes, both sides, as they go on the wire.
    name = b"fuzz glxgears"
    hello = struct.pack("<III", 1, 0, len(name)) + name
    client = header(HELLO, hello, 1) + header(AUTH, bytes(32), 2)
    write(a.out, "fuzz_handshake_server", client)
    write(a.out, "fuzz_handshake_server", header(HELLO, struct.pack("<III", 1, 1, 0), 1))
    server = header(CHALLENGE, bytes(range(32)), 1) + header(WELCOME, welcome(), 2)
    write(a.out, "fuzz_handshake_client", server)
    write(a.out, "fuzz_handshake_client", header(CHALLENGE, bytes(32), 1) +
          header(REFUSED, b"wrong secret", 2))
    write(a.out, "fuzz_framing", client + header(BYE, b"", 3))

    # Replies: the first byte splits the input; then (u16 length, bytes) per command, each
    # command chosen by (u32 pname, u8 which).
    replies = bytearray([2])
    # A REPLY's results follow its request id, which the reader never sees.
    for which, pname, body in [(0, 0x0BA2, struct.pack("<Q", 16) + bytes(16)),
                               (5, 0, struct.pack("<Q", 0x0500)),
                               (7, 0, struct.pack("<QQ", 4, 4) + b"log\0" + bytes(4))]:
        replies += struct.pack("<IB", pname, which) + struct.pack("<H", len(body)) + body
    replies += header(REPLY, struct.pack("<QQ", 1, 7), 1) + header(ERROR, b"GL error", 2)
    write(a.out, "fuzz_replies", bytes(replies))

    conf = os.path.join(os.path.dirname(__file__), "..", "..", "conf")
    for f in sorted(os.listdir(conf)):
        if f.endswith(".toml"):
            write(a.out, "fuzz_config", open(os.path.join(conf, f), "rb").read())
    return 0


if __name__ == "__main__":
    sys.exit(main())
