#!/bin/bash
# test_launch_programs.sh CONFIG: `crlaunch conf/CONFIG.toml -- PROGRAM` works for the programs
# that work directly, through the example configuration as it stands (one-server, or
# wall-2x2 with perf on both sides and follow_window):
#  - the public piglit list in both modes: every test that passes directly passes (window
#    mode checks with glReadPixels, so the program reads back what the servers drew);
#  - glmark2 --validate, in a window and off-screen: the same per-scene results;
#  - glretrace of a recorded glxgears trace: every frame it reads back (-s) equals the direct
#    replay's (frame 0 excepted, which differs between two direct replays too); exactly on one
#    server, and within 1 per channel and 2 pixels on the wall (why: test_wall_programs.sh).
cfg=${1:?usage: test_launch_programs.sh one-server|wall-2x2}
source "$(dirname "$0")/lib.sh"
setup "launch_programs_${cfg//-/_}"
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
conf=$(cd "$it_src_dir/../../conf" && pwd)/$cfg.toml
require_file "$TESSERA_CRLAUNCH" "$conf"
require_cmd apitrace glretrace glxgears glmark2
require_faker
start_xvfb
# --out here puts this test's directory in the servers' command lines, for no_leftovers.
LAUNCH=("$TESSERA_CRLAUNCH" "$conf" --out "$PWD/out" --)
tol=()
[ "$cfg" = one-server ] || tol=(--tol 1 --max-bad 2)

expected=""
[ "$cfg" = wall-2x2 ] && expected=$it_src_dir/data/piglit-wall-expected.txt
PIGLIT_EXPECTED=$expected piglit_like_direct "$cfg" "${LAUNCH[@]}"
no_leftovers "crlaunch, after the piglit list"

glmark2_like_direct "$cfg" "${LAUNCH[@]}"

say "recording glxgears"
timeout -k 5 3 apitrace trace -o g.trace glxgears >trace.log 2>&1
apitrace trim --frames=0-29 -o g30.trace g.trace >trim.log 2>&1 || fail "apitrace trim failed"
mkdir -p direct launched
timeout -k 5 150 glretrace -s direct/ g30.trace >direct.log 2>&1
check_exit $? ok "glretrace direct" || show_tail direct.log
timeout -k 5 300 "${LAUNCH[@]}" glretrace -s "$PWD/launched/" g30.trace >launched.log 2>&1
check_exit $? ok "crlaunch $cfg -- glretrace" || show_tail launched.log
frames=($(ls direct))
[ "${#frames[@]}" -ge 10 ] || soft_fail "the direct replay wrote only ${#frames[@]} frames"
n=0
for f in "${frames[@]:1}"; do
  same_image "direct/$f" "launched/$f" "${tol[@]}" --diff "diff-$f" && n=$((n + 1)) &&
    rm -f "diff-$f"
done
say "glretrace: $n of $((${#frames[@]} - 1)) frames equal direct"
no_leftovers "crlaunch"
finish
