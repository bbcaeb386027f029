#!/bin/bash
# The stream end to end: programs run unmodified through the faker with CR_SPU_CHAIN=pack,
# their calls travel over loopback TCP to a real crserver, which renders them with OSMesa
# and writes each frame as a PNG.
#  - tessera-testdraw --scene basic: the server's frame equals the program's direct frame
#    exactly (both are Mesa llvmpipe; nothing in the scene depends on the window system).
#  - glxinfo -B through the stream names the server's renderer.
#  - glxgears runs and the server writes frames.
#  - a stream recorded to a file and replayed by crserver --replay, and by crreplay into a
#    running server and into a local render, gives the same frame.
source "$(dirname "$0")/lib.sh"
setup stream
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER" "$TESSERA_CRREPLAY"
require_faker
start_xvfb

start_server frames
timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out

faked pack "pack.server=$ADDR"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic >pack.out 2>pack.err
check_exit $? ok "tessera-testdraw through the stream" || show_tail pack.err
check_faker_stderr pack.err
expect_frame frames direct.png "tessera-testdraw through the stream"

direct_renderer=$(glxinfo -B | grep 'OpenGL renderer string')
timeout -k 5 100 "${FAKED[@]}" glxinfo -B >glxinfo.out 2>glxinfo.err
check_exit $? ok "glxinfo through the stream" || show_tail glxinfo.err
check_faker_stderr glxinfo.err
grep -qF "$direct_renderer" glxinfo.out ||
  soft_fail "glxinfo through the stream does not show the server's renderer ($direct_renderer)"
# glxinfo asks for core profiles from GL 4.6 down: the versions the server lacks are refused,
# and the one it makes is a core profile, as directly.
direct_core=$(glxinfo -B | grep 'OpenGL core profile version string')
grep -qF "$direct_core" glxinfo.out ||
  soft_fail "glxinfo through the stream does not show the core profile ($direct_core)"

start_server gears
faked pack "pack.server=$ADDR"
timeout -k 5 2 "${FAKED[@]}" glxgears >gears.out 2>gears.err
check_exit $? timeout "glxgears through the stream"
check_faker_stderr gears.err
n=$(find gears -name 'frame-w1-*.png' | wc -l)
[ "$n" -ge 2 ] || soft_fail "glxgears through the stream: the server wrote $n frames"
say "glxgears: $n frames on the server"

# Record to a file, then replay it into a server of our own.
faked pack "pack.server=file://$PWD/testdraw.tsr"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic >rec.out 2>rec.err
check_exit $? ok "tessera-testdraw recorded to a file" || show_tail rec.err
check_faker_stderr rec.err
mkdir -p replay
timeout -k 5 100 "$TESSERA_CRSERVER" --replay testdraw.tsr --options "render.frame_dir=$PWD/replay" \
  >replay.log 2>&1
check_exit $? ok "crserver --replay" || show_tail replay.log
expect_frame replay direct.png "crserver --replay"

# crreplay: the same recording into a running server, and into a local render.
start_server replayed
timeout -k 5 100 "$TESSERA_CRREPLAY" testdraw.tsr --server "$ADDR" >crreplay.log 2>&1
check_exit $? ok "crreplay into a server" || show_tail crreplay.log
check_faker_stderr crreplay.log
expect_frame replayed direct.png "crreplay into a server"
mkdir -p local
timeout -k 5 100 "$TESSERA_CRREPLAY" testdraw.tsr --options "render.frame_dir=$PWD/local" \
  >crreplay-local.log 2>&1
check_exit $? ok "crreplay into a local render" || show_tail crreplay-local.log
expect_frame local direct.png "crreplay into a local render"
finish
