#!/bin/bash
# The program's own window shows its picture (pack.show, tilesort.show): a screenshot of the
# window (xwd) taken through one server equals the direct one exactly, and through the 2x2
# wall within 1 per channel.
# - glxdemo draws one still picture at every Expose: its window, directly and through.
# - glxgears animates without end: it is stopped (SIGSTOP) and its window must show one of
#   the last two frames the servers drew (the wall's assembled by crwall): the newest when
#   the stop fell after its swap returned, the one before when it fell while the servers
#   were still on the newest (the copy comes after the swap). Up to 10 stops.
# - show=false leaves the window as it was (black here: Xvfb's background) and the servers'
#   frames as they were.
source "$(dirname "$0")/lib.sh"
setup window_show
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
TESSERA_CRWALL=${TESSERA_CRWALL:-$TESSERA_BUILD_DIR/bin/crwall}
xwd2png=$it_src_dir/../../tools/setup/xwd2png.py
require_cmd glxdemo glxgears xwd xwininfo /usr/bin/python3
require_file "$TESSERA_CRSERVER" "$TESSERA_CRWALL" "$TESSERA_IMGCMP" "$xwd2png"
require_faker
start_xvfb

# The test's Xvfb has no other top-level window: the program's is the root's only child.
program_window() {
  xwininfo -root -children 2>/dev/null | awk '$1 ~ /^0x/ { print $1; exit }'
}

# shot WINDOW OUT.png: the window's contents as X has them.
shot() {
  xwd -id "$1" -silent >"$2.xwd" 2>/dev/null && /usr/bin/python3 "$xwd2png" "$2.xwd" "$2" >/dev/null
}

# colours PNG: how many colours the picture has (1: a blank window).
colours() {
  /usr/bin/python3 -c 'import sys; from PIL import Image
print(len(Image.open(sys.argv[1]).convert("RGB").getcolors(1 << 24)))' "$1"
}

# glxdemo_shot NAME [ENV...]: glxdemo (through ENV, e.g. the faker), and its window once two
# looks in a row agree and it is no longer blank (or after 20 s, whatever it shows), as
# NAME.png.
glxdemo_shot() {
  local name=$1 wid="" got=0 pid
  shift
  "$@" glxdemo >"$name.out" 2>&1 </dev/null &
  pid=$!
  it_pids+=("$pid")
  rm -f "$name.png"
  for _ in $(seq 100); do
    kill -0 "$pid" 2>/dev/null || break
    [ -z "$wid" ] && wid=$(program_window)
    if [ -n "$wid" ] && shot "$wid" "$name-now.png"; then
      if [ -e "$name.png" ] && [ "$(colours "$name-now.png")" -gt 1 ] &&
        "$TESSERA_IMGCMP" "$name.png" "$name-now.png" --tol 0 --max-bad 0 >/dev/null 2>&1; then
        got=1
        break
      fi
      mv "$name-now.png" "$name.png"
    fi
    sleep 0.2
  done
  kill -0 "$pid" 2>/dev/null || { show_tail "$name.out"; soft_fail "$name: glxdemo ended early"; }
  kill -TERM "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  [ -e "$name.png" ] || { soft_fail "$name: no screenshot of window '$wid'"; return 1; }
  [ "$got" = 1 ] || say "$name: the window did not settle on a picture in 20 s"
  check_faker_stderr "$name.out"
  return 0
}

say "glxdemo directly"
glxdemo_shot direct
[ -e direct.png ] && [ "$(colours direct.png)" -gt 1 ] || fail "glxdemo draws nothing directly"

start_server one
faked pack "pack.server=$ADDR"
say "glxdemo through one server"
glxdemo_shot one "${FAKED[@]}" && same_image direct.png one.png --diff diff-one.png

start_wall wall 4
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2;tilesort.show=true"
say "glxdemo through the 2x2 wall"
glxdemo_shot wall "${FAKED[@]}" && same_image direct.png wall.png --tol 1 --diff diff-wall.png

# Off: the window keeps X's background, while the server still draws. The shot is taken
# once the server has the frame, and a moment after: with show on, the picture would be in
# the window when the swap returned.
start_server off
faked pack "pack.server=$ADDR;pack.show=false"
say "glxdemo through one server, show=false"
"${FAKED[@]}" glxdemo >off.out 2>&1 </dev/null &
off_pid=$!
it_pids+=("$off_pid")
for _ in $(seq 100); do
  [ -e off/frame-w1-000000.png ] && break
  sleep 0.2
done
sleep 1
wid=$(program_window)
if [ -n "$wid" ] && shot "$wid" off.png; then
  [ "$(colours off.png)" = 1 ] ||
    soft_fail "with pack.show=false the window shows $(colours off.png) colours, expected blank"
else
  soft_fail "with pack.show=false: no screenshot of window '$wid'"
fi
kill -TERM "$off_pid" 2>/dev/null
wait "$off_pid" 2>/dev/null
[ -e off/frame-w1-000000.png ] && same_image direct.png off/frame-w1-000000.png ||
  soft_fail "with pack.show=false the server's frame is not glxdemo's picture"
check_faker_stderr off.out

# gears_stopped NAME DIR REFERENCE-CMD TOL [ENV...]: glxgears through ENV with frames in
# DIR; stopped once frames come, its window must equal what REFERENCE-CMD K OUT.png makes of
# the servers' newest frame (K=1) or the one before (K=2). Up to 10 stops.
gears_stopped() {
  local name=$1 dir=$2 ref=$3 tol=$4 pid wid="" ok=0 try
  shift 4
  "$@" glxgears >"$name.out" 2>&1 </dev/null &
  pid=$!
  it_pids+=("$pid")
  for _ in $(seq 150); do
    [ "$(find "$dir" -name '*.png' 2>/dev/null | wc -l)" -ge 8 ] && break
    sleep 0.2
  done
  wid=$(program_window)
  for try in $(seq 10); do
    kill -STOP "$pid" 2>/dev/null || break
    # The server writes a frame before it answers the swap; the frame may still be
    # being written when the program stops: a moment lets it land.
    sleep 0.5
    if [ -n "$wid" ] && shot "$wid" "$name.png"; then
      for k in 1 2; do
        if "$ref" "$k" "$name-ref.png" &&
          "$TESSERA_IMGCMP" "$name-ref.png" "$name.png" --tol "$tol" --max-bad 0 >/dev/null 2>&1
        then
          ok=1
          break 2
        fi
      done
    fi
    kill -CONT "$pid"
    sleep 0.3
  done
  kill -CONT "$pid" 2>/dev/null
  kill -TERM "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  if [ "$ok" = 1 ]; then
    say "$name: the stopped window shows the servers' frame $k from the newest (stop $try)"
  else
    soft_fail "$name: in 10 stops the window never showed the servers' last frame"
    [ -e "$name-ref.png" ] && same_image "$name-ref.png" "$name.png" --tol "$tol" \
      --diff "diff-$name.png"
  fi
  check_faker_stderr "$name.out"
}

# newest_one K OUT / newest_wall K OUT: the servers' K-th newest frame (K=1 the newest).
newest_one() {
  local f
  f=$(find gears1 -name 'frame-w1-*.png' | sort | tail -n "$1" | head -n1)
  [ -n "$f" ] && cp "$f" "$2"
}
newest_wall() {
  local last
  last=$(find gears4 -name 'frame-tile3-*.png' | sort | tail -n1 | sed 's/.*-0*\([0-9][0-9]*\)\.png/\1/')
  [ -n "$last" ] && [ "$last" -ge $(($1 - 1)) ] &&
    "$TESSERA_CRWALL" --tiles "0:0,0,150,150;1:150,0,150,150;2:0,150,150,150;3:150,150,150,150" \
      --dir gears4 --frame $((last - $1 + 1)) --out "$2" >/dev/null 2>&1
}

start_server gears1
faked pack "pack.server=$ADDR"
say "glxgears through one server, stopped"
gears_stopped gears-one gears1 newest_one 0 "${FAKED[@]}"

start_wall gears4 4
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2;tilesort.show=true"
say "glxgears through the 2x2 wall, stopped"
gears_stopped gears-wall gears4 newest_wall 1 "${FAKED[@]}"

finish
