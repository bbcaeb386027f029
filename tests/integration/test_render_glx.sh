#!/bin/bash
# render.backend=glx: crserver draws into real X windows on a private Xvfb.
#  - tessera-testdraw --scene basic through pack into such a server: the frame PNG equals the
#    program's direct frame exactly.
#  - while a program runs, the server's window exists on the X display (xwininfo finds it by
#    its title, at the program's size), and what it shows (xwd, converted with
#    tools/setup/xwd2png.py) equals the last frame the server wrote.
#  - a display that cannot be opened is named in the server's error.
#  - the render SPU's unit tests of the glx backend, which need a display, run on this one.
source "$(dirname "$0")/lib.sh"
setup render_glx
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER"
require_faker
require_cmd xwininfo xwd /usr/bin/python3
/usr/bin/python3 -c 'import PIL' 2>/dev/null || skip "python3-pil is not installed"
xwd2png=$it_src_dir/../../tools/setup/xwd2png.py
render_tests=$TESSERA_BUILD_DIR/bin/render_tests
start_xvfb

# glx_server NAME: like lib.sh's start_server, with the glx backend on our display.
glx_server() {
  mkdir -p "$1"
  "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file "$1.port" \
    --options "render.backend=glx;render.display=$DISPLAY;render.frame_dir=$PWD/$1" \
    >"$1.log" 2>&1 </dev/null &
  it_pids+=("$!")
  for _ in $(seq 500); do
    [ -s "$1.port" ] && break
    sleep 0.1
  done
  [ -s "$1.port" ] || { show_tail "$1.log"; fail "crserver ($1) did not start"; }
  ADDR=$(cat "$1.port")
  say "crserver $1 (glx) on $ADDR"
}

timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out

glx_server frames
faked pack "pack.server=$ADDR"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic >pack.out 2>pack.err
check_exit $? ok "tessera-testdraw through the stream" || show_tail pack.err
check_faker_stderr pack.err
expect_frame frames direct.png "tessera-testdraw into the glx backend"

# A program that keeps drawing; stopped (SIGSTOP) once frames come, so its window stays.
glx_server live
faked pack "pack.server=$ADDR"
"${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic --frames 100000 --size 200x150 \
  >live.out 2>live.err </dev/null &
prog=$!
it_pids+=("$prog")
for _ in $(seq 500); do
  [ -e live/frame-w1-000002.png ] && break
  sleep 0.1
done
[ -e live/frame-w1-000002.png ] || { show_tail live.err; show_tail live.log; fail "no frames from the running program"; }
kill -STOP "$prog"
xwininfo -root -tree >tree.txt
line=$(grep -F '"Tessera frame window 1"' tree.txt | head -n1)
if [ -z "$line" ]; then
  soft_fail "no X window titled 'Tessera frame window 1' (xwininfo -root -tree in tree.txt)"
else
  say "server window: $line"
  echo "$line" | grep -q ' 200x150+' || soft_fail "the server's window is not 200x150: $line"
  wid=$(echo "$line" | awk '{print $1}')
  # The window shows the last swap. One more swap may still complete after the stop; the
  # newest frame file is compared, and looked at again if it changed under us.
  same=0
  for _ in $(seq 100); do
    newest=$(find live -name 'frame-w1-*.png' | sort | tail -n1)
    xwd -id "$wid" -silent >window.xwd && /usr/bin/python3 "$xwd2png" window.xwd window.png >/dev/null &&
      "$TESSERA_IMGCMP" window.png "$newest" --tol 0 --max-bad 0 >cmp.out 2>&1 &&
      [ "$newest" = "$(find live -name 'frame-w1-*.png' | sort | tail -n1)" ] && { same=1; break; }
    sleep 0.2
  done
  [ "$same" = 1 ] || soft_fail "the X window's pixels (window.png) differ from $newest: $(cat cmp.out)"
fi
kill -KILL "$prog" 2>/dev/null
wait "$prog" 2>/dev/null

# A display that cannot be opened fails the client's chain with its name.
mkdir -p bad
"$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file bad.port \
  --options "render.backend=glx;render.display=:4711" >bad.log 2>&1 </dev/null &
it_pids+=("$!")
for _ in $(seq 500); do
  [ -s bad.port ] && break
  grep -q ":4711" bad.log 2>/dev/null && break
  sleep 0.1
done
if [ -s bad.port ]; then
  faked pack "pack.server=$(cat bad.port)"
  timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene basic >bad.out 2>bad.err
fi
for _ in $(seq 250); do
  grep -q "cannot open the X display ':4711'" bad.log && break
  sleep 0.1
done
grep -q "cannot open the X display ':4711'" bad.log ||
  { soft_fail "a bad render.display is not named in the server's log"; show_tail bad.log; }

if [ -x "$render_tests" ]; then
  timeout -k 5 500 "$render_tests" --gtest_filter='*/glx:RenderGlx.*' >unit.out 2>&1
  check_exit $? ok "render_tests of the glx backend" || show_tail unit.out 30
else
  soft_fail "$render_tests is missing (not built?)"
fi
finish
