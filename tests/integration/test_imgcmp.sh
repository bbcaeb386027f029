#!/bin/bash
# crimgcmp itself: exit codes 0/1/2 and the report, on pictures made by tessera-testdraw
# (direct, no faker). Also checks that the test program is deterministic, which every
# direct-versus-faker comparison relies on.
source "$(dirname "$0")/lib.sh"
setup imgcmp
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP"
start_xvfb

draw() {
  timeout -k 5 100 "$TESSERA_TESTDRAW" "$@" >>draw.log 2>&1 || {
    show_tail draw.log
    fail "tessera-testdraw $* failed"
  }
}
draw --out a.png
draw --out a2.png
draw --out a3.png --fbconfig
draw --out b.png --frames 2
draw --out small.png --size 200x100
echo "not a png" >junk.png

# cmp EXPECTED_RC A B [ARGS]
cmp_rc() {
  local want=$1 out rc
  shift
  out=$("$TESSERA_IMGCMP" "$@" 2>&1)
  rc=$?
  echo "crimgcmp $*: rc=$rc: $out"
  [ "$rc" = "$want" ] || soft_fail "crimgcmp $* exited $rc, expected $want"
  REPLY=$out
}

cmp_rc 0 a.png a2.png
[[ $REPLY == "256x256 bad=0 "*"maxdiff=0 "* ]] || soft_fail "unexpected report: $REPLY"
cmp_rc 0 a.png a3.png # the same picture whichever GLX path made the window
cmp_rc 1 a.png b.png
bad=$(sed -n 's/.* bad=\([0-9]*\) .*/\1/p' <<<"$REPLY")
maxdiff=$(sed -n 's/.* maxdiff=\([0-9]*\) .*/\1/p' <<<"$REPLY")
[[ $bad =~ ^[0-9]+$ && $bad -gt 0 ]] || soft_fail "frame 1 should differ from frame 0: $REPLY"
cmp_rc 0 a.png b.png --max-bad "$bad"
cmp_rc 1 a.png b.png --max-bad $((bad - 1))
cmp_rc 0 a.png b.png --tol "$maxdiff"
cmp_rc 1 a.png b.png --tol $((maxdiff - 1))
cmp_rc 1 a.png b.png --diff diff.png
[ -s diff.png ] || soft_fail "--diff wrote no picture"
cmp_rc 0 a.png diff.png --max-bad 100000000 # same size, readable
cmp_rc 2 a.png small.png
[[ $REPLY == *"size mismatch"* ]] || soft_fail "no size mismatch report: $REPLY"
cmp_rc 2 a.png junk.png
cmp_rc 2 a.png missing.png
cmp_rc 2 a.png
cmp_rc 2 a.png b.png --tol
cmp_rc 2 a.png b.png --tol -3
finish
