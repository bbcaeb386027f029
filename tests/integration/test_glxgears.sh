#!/bin/bash
# glxgears, unmodified, for about 2 s through print,passthrough: it must keep running until
# the timeout stops it, the faker must report no errors, and the print log must show the
# context setup, the drawing and the buffer swaps.
source "$(dirname "$0")/lib.sh"
setup glxgears
require_cmd glxgears
require_faker
start_xvfb

say "glxgears through the faker"
faked print,passthrough "print.file=$PWD/print.log"
timeout -k 5 2 "${FAKED[@]}" glxgears >stdout.log 2>stderr.log
rc=$?
check_exit $rc timeout "glxgears through the faker" || show_tail stderr.log
check_faker_stderr stderr.log
if require_log print.log; then
  echo "print log: $(wc -l <print.log) lines; most frequent commands:"
  grep -o '^[A-Za-z0-9_]*' print.log | sort | uniq -c | sort -rn | head -8
  expect_lines print.log '^glX(CreateContext|CreateNewContext|CreateContextAttribsARB)\(' \
    '^glX(MakeCurrent|MakeContextCurrent)\(' '^glXSwapBuffers\(' '^(glBegin|glVertex3f|glCallList)\('
  swaps=$(grep -c '^glXSwapBuffers(' print.log)
  [ "$swaps" -ge 2 ] || soft_fail "only $swaps glXSwapBuffers in 2 s"
fi
finish
