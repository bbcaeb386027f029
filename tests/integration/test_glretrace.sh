#!/bin/bash
# Replays a glxgears trace with glretrace directly, through the faker into the system libGL,
# and through the stream to a real crserver, and compares every frame exactly (but frame 0, which differs even between two direct replays). glretrace
# dlopens libGL.so.1 itself, so this goes through the dlopen hook too. The trace is recorded
# here, directly, because traces are not portable between machines' GL drivers.
source "$(dirname "$0")/lib.sh"
setup glretrace
require_cmd apitrace glretrace glxgears
require_faker
start_xvfb

say "recording glxgears"
timeout -k 5 3 apitrace trace -o g.trace glxgears >trace.log 2>&1
rc=$?
[ "$rc" = 124 ] || [ "$rc" = 0 ] || { show_tail trace.log; fail "apitrace trace exited $rc"; }
apitrace trim --frames=0-59 -o g60.trace g.trace >trim.log 2>&1 || {
  show_tail trim.log
  fail "apitrace trim failed"
}
mkdir direct faker
say "replaying direct"
timeout -k 5 150 glretrace -s direct/ g60.trace >direct.log 2>&1
check_exit $? ok "glretrace direct" || show_tail direct.log
say "replaying through the faker"
faked print,passthrough "print.file=$PWD/print.log;print.filter=glXSwapBuffers,glXMakeCurrent"
timeout -k 5 150 "${FAKED[@]}" glretrace -s faker/ g60.trace >faker.log 2>&1
check_exit $? ok "glretrace through the faker" || show_tail faker.log
check_faker_stderr faker.log
grep -h Rendered direct.log faker.log

frames=(direct/*.png)
[ -e "${frames[0]}" ] || fail "direct replay wrote no frames"
# 3 s of glxgears are ~900 frames on an idle 2-core machine; far fewer means a broken trace.
[ "${#frames[@]}" -ge 20 ] || soft_fail "direct replay wrote only ${#frames[@]} frames"
nfaker=$(find faker -name '*.png' | wc -l)
[ "$nfaker" = "${#frames[@]}" ] || soft_fail "faker replay wrote $nfaker frames, direct ${#frames[@]}"
np=0
nf=0
for f in "${frames[@]:1}"; do
  b=$(basename "$f")
  if [ ! -e "faker/$b" ]; then
    nf=$((nf + 1))
    continue
  fi
  if same_image "$f" "faker/$b" --diff "diff-$b"; then
    np=$((np + 1))
    rm -f "diff-$b"
  else
    nf=$((nf + 1))
  fi
done
echo "frames 1..: $np identical, $nf different or missing"
if require_log print.log; then
  swaps=$(grep -c '^glXSwapBuffers(' print.log)
  [ "$swaps" -ge "${#frames[@]}" ] ||
    soft_fail "print log has $swaps glXSwapBuffers for ${#frames[@]} frames"
fi

say "replaying through the stream (pack -> crserver)"
start_server server
mkdir stream
faked pack "pack.server=$ADDR"
timeout -k 5 300 "${FAKED[@]}" glretrace -s stream/ g60.trace >stream.log 2>&1
check_exit $? ok "glretrace through the stream" || show_tail stream.log
check_faker_stderr stream.log
np=0
nf=0
for f in "${frames[@]:1}"; do
  b=$(basename "$f")
  if [ -e "stream/$b" ] && same_image "$f" "stream/$b" --diff "diff-stream-$b"; then
    np=$((np + 1))
  else
    nf=$((nf + 1))
  fi
done
echo "through the stream, frames 1..: $np identical, $nf different or missing"
finish
