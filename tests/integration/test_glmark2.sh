#!/bin/bash
# glmark2 --validate: every scene checks its own pixels. glmark2 dlopens libGL.so, so this is
# the dlopen hook with plain LD_PRELOAD. The per-scene results through the faker must equal
# the direct ones. print logs only the context setup and the validation reads (--validate
# never swaps: it checks pixels with glReadPixels), to show the faker saw both the GLX calls
# and the GL ones glmark2 looks up with glXGetProcAddress, while staying fast.
source "$(dirname "$0")/lib.sh"
setup glmark2
require_cmd glmark2
require_faker
start_xvfb

say "glmark2 --validate direct"
timeout -k 5 200 glmark2 --validate >direct.log 2>&1
check_exit $? ok "glmark2 direct" || show_tail direct.log
say "glmark2 --validate through the faker"
faked print,passthrough "print.file=$PWD/print.log;print.filter=glXMakeCurrent,glXCreate*,glReadPixels"
timeout -k 5 200 "${FAKED[@]}" glmark2 --validate >faker.log 2>&1
check_exit $? ok "glmark2 through the faker" || show_tail faker.log
check_faker_stderr faker.log

grep -E '^\[.*\] .*: Validation: ' direct.log >direct.results
grep -E '^\[.*\] .*: Validation: ' faker.log >faker.results
n=$(wc -l <direct.results)
echo "direct: $n scenes, $(grep -c 'Validation: Success' direct.results) Success," \
  "$(grep -c 'Validation: Unknown' direct.results) Unknown," \
  "$(grep -c 'Validation: Failure' direct.results) Failure"
[ "$n" -ge 20 ] || soft_fail "direct glmark2 validated only $n scenes"
if ! diff -u direct.results faker.results >results.diff; then
  soft_fail "glmark2 validation differs through the faker:"
  cat results.diff >&2
fi
if require_log print.log; then
  expect_lines print.log '^glXCreateNewContext\(' '^glXMakeCurrent\(' '^glReadPixels\('
  bad=$(grep -Ev '^(glXMakeCurrent|glXCreate[A-Za-z]*|glReadPixels)\(' print.log | head -3)
  [ -z "$bad" ] || soft_fail "print.filter let other commands through: $bad"
fi
finish
