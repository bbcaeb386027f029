#!/bin/bash
# glxinfo -B through the faker must describe the same GL as without it: renderer, versions
# of the compatibility, core and ES profiles, and direct rendering.
source "$(dirname "$0")/lib.sh"
setup glxinfo
require_cmd glxinfo
require_faker
start_xvfb

timeout -k 5 100 glxinfo -B >direct.txt 2>direct.err
check_exit $? ok "glxinfo -B direct" || { show_tail direct.err; finish; }
faked print,passthrough "print.file=$PWD/print.log"
timeout -k 5 100 "${FAKED[@]}" glxinfo -B >faker.txt 2>faker.err
check_exit $? ok "glxinfo -B through the faker" || show_tail faker.err
check_faker_stderr faker.err

strings_of() { grep -E '^(OpenGL .*string:|direct rendering:)' "$1"; }
strings_of direct.txt >direct.strings
strings_of faker.txt >faker.strings
cat direct.strings
for key in 'OpenGL renderer string' 'OpenGL version string' 'OpenGL core profile version string'; do
  grep -q "^$key:" direct.strings || soft_fail "direct glxinfo printed no '$key'"
done
if ! diff -u direct.strings faker.strings >strings.diff; then
  soft_fail "glxinfo -B differs through the faker:"
  cat strings.diff >&2
fi
require_log print.log && expect_lines print.log '^glXMakeCurrent\(' '^glGetString\('
finish
