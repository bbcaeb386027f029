#!/bin/bash
# crlaunch with conf/one-server.toml: it starts the server, runs the program under the faker,
# stops the server and returns the program's status.
#  - tessera-testdraw's own glReadPixels, and the wall image crlaunch writes with --out,
#    equal the direct picture; --frames N ends the program after N frames (and so does
#    CR_FRAMES, with CR_OUT for --out);
#  - the program's exit status is crlaunch's;
#  - --dry-run prints the server command and the program's environment and runs nothing;
#  - every example in conf/ loads in crlaunch; a configuration error exits 2 naming file
#    and line;
#  - crserver --config FILE --name NAME runs one server of a file by itself.
# After every run no process of it is left.
source "$(dirname "$0")/lib.sh"
setup launch
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
conf=$(cd "$it_src_dir/../../conf" && pwd)
require_file "$TESSERA_CRLAUNCH" "$TESSERA_CRSERVER" "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" \
  "$conf/one-server.toml"
require_faker
start_xvfb

# launch NAME ARGS...: crlaunch ARGS, output in NAME.out/NAME.err, status in RC.
launch() {
  local name=$1
  shift
  timeout -k 5 300 "$TESSERA_CRLAUNCH" "$@" >"$name.out" 2>"$name.err"
  RC=$?
}

timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out
timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --frames 2 --out direct2.png >direct2.out 2>&1
check_exit $? ok "direct tessera-testdraw --frames 2" || show_tail direct2.out

say "one server, the program's own read-back and the wall image"
launch run1 "$conf/one-server.toml" --out "$PWD/run1" -- "$TESSERA_TESTDRAW" --scene basic \
  --out "$PWD/app1.png"
check_exit $RC ok "crlaunch one-server.toml" || show_tail run1.err
check_faker_stderr run1.err
same_image direct.png app1.png --diff diff-app1.png
same_image direct.png run1/wall.png --diff diff-wall1.png
expect_lines run1.err "server 'server0' is ready on tcp://127.0.0.1:[0-9]+" \
  "wall image: $PWD/run1/wall.png \(frame 0, 256x256\)" "logs: $PWD/run1/logs"
[ -s run1/logs/server-server0.log ] || [ -e run1/logs/server-server0.log ] ||
  soft_fail "no server log in run1/logs"
no_leftovers "crlaunch one-server.toml"

say "--frames 2 ends a 50-frame program after its second frame"
launch run2 "$conf/one-server.toml" --frames 2 --out "$PWD/run2" -- "$TESSERA_TESTDRAW" \
  --scene basic --frames 50 --out "$PWD/never.png"
check_exit $RC ok "crlaunch --frames 2" || show_tail run2.err
check_faker_stderr run2.err
n=$(find run2/frames -name 'frame-w1-*.png' | wc -l)
[ "$n" = 2 ] || soft_fail "--frames 2: the server wrote $n frames"
[ -e never.png ] && soft_fail "--frames 2: the program ran to its end (it wrote never.png)"
same_image direct2.png run2/wall.png --diff diff-wall2.png
no_leftovers "crlaunch --frames 2"

say "the same with CR_FRAMES and CR_OUT"
CR_FRAMES=2 CR_OUT=$PWD/run3 CR_CONFIG=$conf/one-server.toml launch run3 -- "$TESSERA_TESTDRAW" \
  --scene basic --frames 50
check_exit $RC ok "crlaunch with CR_FRAMES, CR_OUT, CR_CONFIG" || show_tail run3.err
same_image direct2.png run3/wall.png --diff diff-wall3.png
n=$(find run3/frames -name 'frame-w1-*.png' | wc -l)
[ "$n" = 2 ] || soft_fail "CR_FRAMES=2: the server wrote $n frames"
no_leftovers "crlaunch with CR_FRAMES"

say "the program's exit status is crlaunch's"
launch status "$conf/one-server.toml" --out "$PWD/run-status" -- sh -c 'exit 7'
[ "$RC" = 7 ] || { soft_fail "crlaunch -- sh -c 'exit 7' returned $RC"; show_tail status.err; }
launch notfound "$conf/one-server.toml" --out "$PWD/run-nf" -- "$PWD/no-such-program"
[ "$RC" = 127 ] || soft_fail "a program that does not exist: crlaunch returned $RC, expected 127"
grep -q "cannot run $PWD/no-such-program" notfound.err || soft_fail "no message naming the program"
no_leftovers "crlaunch -- sh -c 'exit 7'"

say "--dry-run"
# A copy of its own, so that no other test's crserver (tests run in parallel) has this path.
cp "$conf/one-server.toml" dry-one.toml
launch dry "$PWD/dry-one.toml" --dry-run --frames 3 -- "$TESSERA_TESTDRAW" --scene basic
check_exit $RC ok "crlaunch --dry-run" || show_tail dry.err
expect_lines dry.out "crserver --config $PWD/dry-one.toml --name server0 --port-file" \
  "LD_PRELOAD=$TESSERA_PRELOAD" "CR_SPU_CHAIN=pack" \
  "CR_SPU_OPTIONS=0.server=tcp://127.0.0.1:<port of server0>" "CR_FRAMES=3" "CR_RANK=0" \
  "CR_SIZE=1" "tessera-testdraw --scene basic" "__GLX_VENDOR_LIBRARY_NAME=tessera" \
  "__EGL_VENDOR_LIBRARY_FILENAMES=.*/glvnd/egl_vendor.d/50_tessera.json" "LD_LIBRARY_PATH=.*/glvnd"
launch dry-wall "$conf/wall-2x2.toml" --dry-run -- glxgears
check_exit $RC ok "crlaunch wall-2x2.toml --dry-run" || show_tail dry-wall.err
# perf first, then tilesort (chain position 1) with the wall crlaunch filled in.
expect_lines dry-wall.out "CR_SPU_CHAIN=perf,tilesort" "1.bucket=uniform_grid" \
  "1.follow_window=true" "1.mural=1024x768" \
  "1.tiles=0:0,0,512,384/1:512,0,512,384/2:0,384,512,384/3:512,384,512,384" \
  "1.servers=tcp://127.0.0.1:<port of tile0>,tcp://127.0.0.1:<port of tile1>,tcp://127.0.0.1:<port of tile2>,tcp://127.0.0.1:<port of tile3>" \
  "--name tile3 --port-file"
pgrep -af -- "--config $PWD/dry-one.toml" | grep -q crserver &&
  soft_fail "--dry-run started a server"
for f in "$conf"/*.toml; do
  launch "dry-$(basename "$f" .toml)" "$f" --dry-run --out "$PWD/dry" -- true
  check_exit $RC ok "crlaunch $f --dry-run" || show_tail "dry-$(basename "$f" .toml).err"
done

say "configuration errors"
printf '[[server]]\nname = "s0"\nport = "seven"\n' >bad-type.toml
launch bad-type bad-type.toml -- true
[ "$RC" = 2 ] || soft_fail "a bad configuration: crlaunch returned $RC, expected 2"
grep -qF 'bad-type.toml:3: server[0].port = "seven": expected an integer, got a string' bad-type.err ||
  soft_fail "bad-type.toml: $(cat bad-type.err)"
printf '[[server]]\nname = "s0"\nchain = [{ spu = "render", frame_dri = "x" }]\n' >bad-option.toml
launch bad-option bad-option.toml -- true
[ "$RC" = 2 ] || soft_fail "an unknown option: crlaunch returned $RC, expected 2"
grep -qF "bad-option.toml:3: server[0].chain[0].frame_dri = \"x\": SPU 'render' has no option 'frame_dri' (its options:" bad-option.err ||
  soft_fail "bad-option.toml: $(cat bad-option.err)"
launch no-program "$conf/one-server.toml"
[ "$RC" = 2 ] || soft_fail "no program: crlaunch returned $RC, expected 2"

say "crserver --config FILE --name NAME"
timeout -k 5 300 "$TESSERA_CRSERVER" --config "$conf/one-server.toml" --name server0 \
  --port-file "$PWD/alone.port" --out "$PWD/alone" >alone.log 2>&1 </dev/null &
it_pids+=("$!")
server_pid=$!
for _ in $(seq 500); do
  [ -s alone.port ] && break
  sleep 0.1
done
[ -s alone.port ] || { show_tail alone.log; fail "crserver --config did not start"; }
faked pack "pack.server=$(cat alone.port)"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic >alone-app.out 2>alone-app.err
check_exit $? ok "tessera-testdraw into crserver --config" || show_tail alone-app.err
for _ in $(seq 250); do
  [ -e alone/frames/frame-w1-000000.png ] && break
  sleep 0.1
done
same_image direct.png alone/frames/frame-w1-000000.png --diff diff-alone.png
kill -TERM "$server_pid"
wait "$server_pid"
check_exit $? ok "crserver --config, stopped with SIGTERM" || show_tail alone.log
"$TESSERA_CRSERVER" --config "$conf/one-server.toml" --name nosuch >noname.log 2>&1
rc=$?
[ $rc = 2 ] || soft_fail "crserver --config with an unknown name returned $rc"
grep -qF "has no server 'nosuch' (its servers: server0)" noname.log ||
  soft_fail "crserver --name nosuch: $(cat noname.log)"
"$TESSERA_CRSERVER" --config "$conf/one-server.toml" --name server0 --chain render >both.log 2>&1
[ $? = 2 ] || soft_fail "crserver --config --chain was accepted"
grep -qF -- "--chain cannot be combined with --config" both.log || soft_fail "$(cat both.log)"
no_leftovers "crserver --config"
finish
