#!/bin/bash
# glmark2 --validate through one server: glmark2 (dlopen of libGL.so, GLX FBConfigs, GLSL,
# VBOs, FBOs, textures, glReadPixels to validate) runs unmodified with CR_SPU_CHAIN=pack
# against a real crserver. Every scene's validation result must equal the direct run's.
source "$(dirname "$0")/lib.sh"
setup stream_glmark2
require_cmd glmark2
require_file "$TESSERA_CRSERVER"
require_faker
start_xvfb

timeout -k 5 300 glmark2 --validate --off-screen >direct.log 2>&1
check_exit $? ok "glmark2 direct" || show_tail direct.log
start_server frames
faked pack "pack.server=$ADDR"
timeout -k 5 600 "${FAKED[@]}" glmark2 --validate --off-screen >stream.log 2>&1
check_exit $? ok "glmark2 through the stream" || show_tail stream.log
check_faker_stderr stream.log
grep -q 'malformed stream' frames.log && soft_fail "the server refused the stream: $(grep -m1 malformed frames.log)"

grep -E '^\[.*\] .*: Validation: ' direct.log >direct.results
grep -E '^\[.*\] .*: Validation: ' stream.log >stream.results
n=$(wc -l <direct.results)
say "direct: $n scenes, $(grep -c 'Validation: Success' direct.results) Success;" \
  "stream: $(grep -c 'Validation: Success' stream.results) Success"
[ "$n" -ge 20 ] || soft_fail "direct glmark2 validated only $n scenes"
if ! diff -u direct.results stream.results >results.diff; then
  soft_fail "glmark2 validation differs through the stream:"
  cat results.diff >&2
fi
finish
