#!/bin/bash
# print.filter: only commands matching one of the globs are logged, and the program still
# runs normally (filtered-out commands are forwarded, not dropped: the picture is unchanged).
source "$(dirname "$0")/lib.sh"
setup print_filter
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP"
require_faker
start_xvfb

timeout -k 5 100 "$TESSERA_TESTDRAW" --out direct.png >direct.out 2>&1
check_exit $? ok "tessera-testdraw direct" || show_tail direct.out
faked print,passthrough "print.file=$PWD/print.log;print.filter=glX*,glDraw*,glCallList"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --out filtered.png >filtered.out 2>filtered.err
check_exit $? ok "tessera-testdraw with print.filter" || show_tail filtered.err
check_faker_stderr filtered.err
same_image direct.png filtered.png --diff diff.png
if require_log print.log; then
  expect_lines print.log '^glXSwapBuffers\(' '^glDrawArrays\(' '^glDrawElements\(' \
    '^glDrawPixels\(' '^glCallList\('
  # glCallList is a whole name, not a prefix: glCallLists must not show.
  others=$(grep -Ev '^(glX[A-Za-z0-9_]*|glDraw[A-Za-z0-9_]*|glCallList)\(' print.log | head -5)
  [ -z "$others" ] || soft_fail "print.filter let other lines through: $others"
fi

# The default destination is stderr.
faked print,passthrough "print.filter=glBitmap"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" >stderr-mode.out 2>stderr-mode.err
check_exit $? ok "tessera-testdraw printing to stderr" || show_tail stderr-mode.err
n=$(grep -c '^glBitmap(' stderr-mode.err)
# One frame: a zero-sized move and the five arrows.
[ "$n" = 6 ] || soft_fail "expected 6 glBitmap lines on stderr, found $n"
finish
