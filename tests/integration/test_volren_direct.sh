#!/bin/bash
# tessera-volren (scenegraph/apps/volren.cpp) run directly on the system GL under Xvfb, and
# through the faker's passthrough chain: a small volume (64x32x32 in 16^3 blocks, 4 frames)
# gives a picture that is not blank, the same on every run and through the faker; --lod
# changes the picture; bad dimensions and a parallel run without GL_CR_synchronization fail
# with a message that says what is wrong.
source "$(dirname "$0")/lib.sh"
setup volren_direct
VOLREN=${TESSERA_VOLREN:-$TESSERA_BUILD_DIR/bin/tessera-volren}
require_file "$VOLREN" "$TESSERA_IMGCMP"
require_faker
require_cmd python3
start_xvfb

SMALL=(--dims "64,32,32" --block 16 --frames 4 --size 256x256)

# volren NAME [ARGS...]: one run, stdout in NAME.out, stderr in NAME.err.
volren() {
  local name=$1
  shift
  timeout -k 5 300 "$VOLREN" "$@" >"$name.out" 2>"$name.err"
}

# not_blank PNG: more than 3% of the pixels differ from the corner pixel (the clear colour)
# and there are over 100 colours: the outline alone is one colour, so slices were drawn and
# blended. (The small volume is only 32 voxels deep, so it is faint.)
not_blank() {
  python3 - "$1" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat = 8, b""
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
assert depth == 8 and ctype in (2, 6), f"unexpected PNG type {depth}/{ctype}"
bpp = 3 if ctype == 2 else 4
raw, stride, prev, rows = zlib.decompress(idat), w * bpp, bytearray(w * bpp), []
for y in range(h):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
px = [r[i:i + 3] for r in rows for i in range(0, stride, bpp)]
background = px[0]
drawn = sum(1 for p in px if p != background)
colours = len(set(px))
print(f"{sys.argv[1]}: {drawn} of {len(px)} pixels drawn, {colours} colours")
sys.exit(0 if drawn * 100 > 3 * len(px) and colours > 100 else 1)
PY
}

volren first "${SMALL[@]}" --png first.png
check_exit $? ok "tessera-volren, first run" || show_tail first.err
volren second "${SMALL[@]}" --png second.png
check_exit $? ok "tessera-volren, second run" || show_tail second.err
if [ -s first.png ] && [ -s second.png ]; then
  not_blank first.png || soft_fail "the picture is blank"
  same_image first.png second.png --diff diff-runs.png && say "two runs give the same picture"
else
  soft_fail "tessera-volren wrote no picture"
fi
# One start line, a frame line per frame, an end line.
expect_lines first.out '^start rank=0 ranks=1 dims=64,32,32 block=16 blocks=16 grid=4,2,2 owned=16 texture_bytes=262144 lod=off sync=none '
[ "$(grep -c '^frame index=[0-3] angle=[0-9.]* drawn=16 full=16 reduced=0 barriers=0 ' first.out)" = 4 ] ||
  soft_fail "first.out does not have four frame lines drawing 16 blocks: $(cat first.out)"
expect_lines first.out '^end frames=4 '

# Through the faker (passthrough to the same system GL): the same picture.
faked passthrough
timeout -k 5 300 "${FAKED[@]}" "$VOLREN" "${SMALL[@]}" --png faked.png >faked.out 2>faked.err
check_exit $? ok "tessera-volren through the faker" || show_tail faked.err
check_faker_stderr faked.err
[ -s faked.png ] && same_image first.png faked.png --diff diff-faked.png &&
  say "through the faker: the same picture"

# Level of detail: the far blocks switch to 4^3 textures, so the picture changes.
volren lod "${SMALL[@]}" --lod --png lod.png
check_exit $? ok "tessera-volren --lod" || show_tail lod.err
if [ -s lod.png ]; then
  not_blank lod.png || soft_fail "the --lod picture is blank"
  "$TESSERA_IMGCMP" first.png lod.png --tol 0 --max-bad 0 >/dev/null 2>&1 &&
    soft_fail "--lod drew the same picture as full resolution"
  grep -Eq '^frame index=3 .* reduced=[1-9]' lod.out || soft_fail "--lod reduced no block: $(cat lod.out)"
fi

# Three ranks through the faker into the null SPU (no server: this checks what the ranks
# send, not the picture): every rank creates the four barriers with count 3 and executes
# the same barriers in the same order, only rank 0 clears, every rank swaps every frame,
# and each rank owns its round-robin share of the blocks.
for r in 0 1 2; do
  faked print,null "print.file=$PWD/rank$r.log;print.filter=glBarrier*,glClear,glXSwapBuffers"
  CR_RANK=$r CR_SIZE=3 timeout -k 5 300 "${FAKED[@]}" "$VOLREN" "${SMALL[@]}" >"rank$r.out" 2>"rank$r.err"
  check_exit $? ok "tessera-volren rank $r of 3 into the null SPU" || show_tail "rank$r.err"
  check_faker_stderr "rank$r.err"
done
if require_log rank0.log && require_log rank1.log && require_log rank2.log; then
  for r in 0 1 2; do
    [ "$(grep -c '^glBarrierCreateCR([0-9]*, 3)$' "rank$r.log")" = 4 ] ||
      soft_fail "rank $r did not create four barriers of count 3"
    [ "$(grep -c '^glXSwapBuffers' "rank$r.log")" = 4 ] || soft_fail "rank $r did not swap 4 times"
    grep -q "^start rank=$r ranks=3 .* owned=[56] .*sync=cr" "rank$r.out" ||
      soft_fail "rank $r: $(head -n 1 "rank$r.out")"
    grep -q '^frame index=3 .* barriers=[1-9]' "rank$r.out" || soft_fail "rank $r executed no barriers"
  done
  [ "$(grep -c '^glClear' rank0.log)" = 4 ] || soft_fail "rank 0 did not clear every frame"
  grep -q '^glClear' rank1.log rank2.log && soft_fail "a rank other than 0 cleared"
  for r in 1 2; do
    cmp -s <(grep '^glBarrierExecCR' rank0.log) <(grep '^glBarrierExecCR' "rank$r.log") ||
      soft_fail "ranks 0 and $r execute different barriers"
  done
  say "3 ranks: $(grep -c '^glBarrierExecCR' rank0.log) barriers each, in the same order"
fi

# expect_error NAME MESSAGE ARGS...: the run fails (status 1) and says MESSAGE on stderr.
expect_error() {
  local name=$1 message=$2
  shift 2
  volren "$name" "$@"
  local rc=$?
  [ $rc = 1 ] || soft_fail "$name: exit status $rc, expected 1"
  grep -qF -- "$message" "$name.err" || soft_fail "$name: stderr does not say '$message': $(cat "$name.err")"
  [ -e "$name.png" ] && soft_fail "$name: wrote a picture"
  return 0
}
expect_error bad-dims "X = 65 is not a multiple of the block size 16" \
  --dims 65,32,32 --block 16 --frames 1 --png bad-dims.png
expect_error bad-dims-text "--dims '64,32': wants X,Y,Z" --dims 64,32 --png bad-dims-text.png
expect_error two-ranks "no GL_CR_synchronization" "${SMALL[@]}" --rank 1 --ranks 2 --png two-ranks.png
CR_RANK=0 CR_SIZE=3 expect_error env-ranks "3 ranks, but this libGL has no GL_CR_synchronization" \
  "${SMALL[@]}" --png env-ranks.png
expect_error bad-rank "--rank 2 is not a rank of 2" "${SMALL[@]}" --rank 2 --ranks 2
expect_error lod-block "--lod: the block size 6 must be a multiple of 4" \
  --dims 12,12,12 --block 6 --lod

finish
