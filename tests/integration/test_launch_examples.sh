#!/bin/bash
# The example configurations in conf/ run through crlaunch:
#  - wall-2x2.toml: tessera-testdraw at the mural's size; its own glReadPixels and the wall
#    image (the four tiles put together) equal the direct picture;
#  - chain-print.toml: the print SPU logs the calls, the server still draws the picture;
#  - record.toml: the stream goes to a file, and crserver --config replays it to the picture;
#  - chain-perf.toml: perf files from both sides;
#  - a server on "another host" (127.0.0.2, reached through a stand-in for ssh that runs the
#    command here) is started, used and stopped like a local one.
source "$(dirname "$0")/lib.sh"
setup launch_examples
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
conf=$(cd "$it_src_dir/../../conf" && pwd)
require_file "$TESSERA_CRLAUNCH" "$TESSERA_CRSERVER" "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP"
require_faker
start_xvfb

# launch NAME ARGS...: crlaunch ARGS, output in NAME.out/NAME.err; checks it succeeded.
launch() {
  local name=$1
  shift
  timeout -k 5 450 "$TESSERA_CRLAUNCH" "$@" >"$name.out" 2>"$name.err"
  check_exit $? ok "crlaunch $name" || show_tail "$name.err" 30
  check_faker_stderr "$name.err"
  no_leftovers "$name"
}

timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out

if [ -e "$TESSERA_SPU_DIR/libtilesortspu.so" ]; then
  say "wall-2x2.toml"
  timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --size 1024x768 --out direct-wall.png \
    >direct-wall.out 2>&1
  launch wall "$conf/wall-2x2.toml" --out "$PWD/wall" -- "$TESSERA_TESTDRAW" --scene basic \
    --size 1024x768 --out "$PWD/app-wall.png"
  same_image direct-wall.png app-wall.png --diff diff-app-wall.png
  same_image direct-wall.png wall/wall.png --diff diff-wall.png
  n=$(find wall/frames -name 'frame-tile*-000000.png' | wc -l)
  [ "$n" = 4 ] || soft_fail "wall-2x2: $n tile images of frame 0, expected 4"
else
  say "SKIPPED wall-2x2.toml: tilesort is not built"
fi

say "chain-print.toml"
launch print "$conf/chain-print.toml" --out "$PWD/print" -- "$TESSERA_TESTDRAW" --scene basic
if require_log print/calls.log; then
  expect_lines print/calls.log '^glXMakeCurrent\(' '^glBegin\(GL_TRIANGLES\)' '^glXSwapBuffers\('
fi
same_image direct.png print/wall.png --diff diff-print.png

say "record.toml, then crserver --config replays the recording"
launch record "$conf/record.toml" --out "$PWD/record" -- "$TESSERA_TESTDRAW" --scene basic
[ -s record/run.tsr ] || soft_fail "record.toml: no recording record/run.tsr"
grep -q "recording of server 'recording': $PWD/record/run.tsr" record.err ||
  soft_fail "record.toml: crlaunch did not say where the recording is"
timeout -k 5 150 "$TESSERA_CRSERVER" --config "$conf/record.toml" --name recording \
  --out "$PWD/record" >replay.log 2>&1
check_exit $? ok "crserver --config record.toml --name recording (replay)" || show_tail replay.log
same_image direct.png record/replay/frame-w1-000000.png --diff diff-replay.png

if [ -e "$TESSERA_SPU_DIR/libperfspu.so" ]; then
  say "chain-perf.toml"
  launch perf "$conf/chain-perf.toml" --out "$PWD/perf" --frames 3 -- "$TESSERA_TESTDRAW" \
    --scene basic --frames 20
  for f in perf/perf-app-0.jsonl perf/perf-server0.jsonl; do
    [ -s "$f" ] || soft_fail "chain-perf.toml: $f was not written"
    grep -q "perf: $PWD/$f\$" perf.err || soft_fail "chain-perf.toml: crlaunch did not name $f"
  done
else
  say "SKIPPED chain-perf.toml: perf is not built"
fi

say "a server on another host, through ssh"
# Stands in for ssh: "fake-ssh [options] HOST COMMAND" runs COMMAND here, as sshd would.
cat >fake-ssh <<'SH'
#!/bin/sh
while [ $# -gt 2 ]; do shift; done
echo "$1" >>"$(dirname "$0")/fake-ssh.hosts"
exec sh -c "$2"
SH
chmod +x fake-ssh
cat >remote.toml <<'TOML'
[[server]]
name = "far"
host = "127.0.0.2"
port = 0
TOML
launch remote remote.toml --ssh "$PWD/fake-ssh -o BatchMode=yes" --out "$PWD/remote" -- \
  "$TESSERA_TESTDRAW" --scene basic --out "$PWD/app-remote.png"
grep -qx 127.0.0.2 fake-ssh.hosts || soft_fail "the server was not started through ssh"
grep -q "server 'far' is ready on tcp://127.0.0.2:[0-9]" remote.err ||
  soft_fail "the remote server's address is not 127.0.0.2: $(grep ready remote.err)"
same_image direct.png app-remote.png --diff diff-app-remote.png
same_image direct.png remote/wall.png --diff diff-remote.png
finish
