#!/bin/bash
# gliv, a GTK2 GtkGLExt image viewer, through crlaunch with conf/one-server.toml and
# conf/wall-2x2.toml: the picture the servers make (the last frame, and the wall's assembled
# image) must be what gliv shows directly (its GL window, by xwd), and no server may die.
# Every frame gliv draws its image in it picks with GL_SELECT (glSelectBuffer, glRenderMode),
# and GL writes the hits into the select buffer long after glSelectBuffer returned: that
# buffer once was the decoder's, freed at once, and the server died of the heap corruption
# at a later query (render SPU, docs/hardening.md). In an ASan build (tools/setup/sanitize.sh)
# the first such write is reported and fails the run.
source "$(dirname "$0")/lib.sh"
setup gliv
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
TESSERA_CRWALL=${TESSERA_CRWALL:-$TESSERA_BUILD_DIR/bin/crwall}
conf=$(cd "$it_src_dir/../../conf" && pwd)
xwd2png=$it_src_dir/../../tools/setup/xwd2png.py
require_cmd gliv xwd xwininfo /usr/bin/python3
require_file "$TESSERA_CRLAUNCH" "$TESSERA_CRWALL" "$TESSERA_IMGCMP" "$conf/one-server.toml" \
  "$conf/wall-2x2.toml"
require_faker
start_xvfb

# Stripes of many colours and a disc, so that a misplaced tile or a wrong texel shows.
/usr/bin/python3 - <<'EOF' || fail "cannot make the test image"
from PIL import Image, ImageDraw
im = Image.new("RGB", (320, 240), (20, 40, 200))
d = ImageDraw.Draw(im)
for i in range(0, 320, 20):
    d.rectangle([i, 0, i + 9, 239], fill=(i % 256, 200 - i // 2, 60 + i // 3))
d.ellipse([60, 40, 260, 200], fill=(240, 240, 30))
im.save("img.png")
EOF
GLIV=(gliv -g -G 400x300+0+0 "$PWD/img.png")

# shows_image PNG: more than two colours (gliv clears to black before the image is loaded).
shows_image() {
  /usr/bin/python3 -c 'import sys; from PIL import Image
sys.exit(0 if len(Image.open(sys.argv[1]).convert("RGB").getcolors(1 << 20)) > 2 else 1)' "$1"
}

say "gliv directly"
"${GLIV[@]}" >direct.out 2>&1 </dev/null &
gliv_pid=$!
it_pids+=("$gliv_pid")
# Its GL drawing area is the child of its top-level window that is larger than 1x1; the
# picture is taken once it shows the image and two looks in a row agree.
wid="" got=0
for _ in $(seq 600); do
  kill -0 "$gliv_pid" 2>/dev/null || break
  if [ -z "$wid" ]; then
    top=$(xwininfo -root -tree 2>/dev/null | awk '/"GLiv - / { print $1; exit }')
    [ -n "$top" ] && wid=$(xwininfo -id "$top" -children 2>/dev/null |
      awk '$1 ~ /^0x/ && $0 !~ / 1x1\+/ { print $1; exit }')
  fi
  if [ -n "$wid" ] && xwd -id "$wid" -silent >direct.xwd 2>/dev/null &&
    /usr/bin/python3 "$xwd2png" direct.xwd now.png >/dev/null 2>&1 && shows_image now.png; then
    if [ -e direct.png ] && "$TESSERA_IMGCMP" direct.png now.png --tol 0 --max-bad 0 >/dev/null 2>&1; then
      got=1
      break
    fi
    mv now.png direct.png
  fi
  sleep 0.2
done
kill -TERM "$gliv_pid" 2>/dev/null
wait "$gliv_pid" 2>/dev/null
[ "$got" = 1 ] || { show_tail direct.out; fail "gliv never showed the image directly (window '$wid')"; }
say "direct picture: $(/usr/bin/python3 -c 'import sys; from PIL import Image; print("%dx%d" % Image.open(sys.argv[1]).size)' direct.png) from window $wid"

# frame_image NAME CONFIG N OUT: swap N of run NAME as one picture (the wall's tiles put
# together).
frame_image() {
  local f
  f=$1/frames/frame-w1-$(printf '%06d' "$3").png
  if [ -e "$f" ]; then
    cp "$f" "$4"
  else
    "$TESSERA_CRWALL" --config "$2" --dir "$1/frames" --frame "$3" --out "$4" >/dev/null 2>&1
  fi
}

# through NAME CONFIG FRAME-GLOB: gliv through crlaunch CONFIG --out NAME until the newest
# frame (FRAME-GLOB in NAME/frames, window 1 or tile 0) has shown the image and two more
# have come (or none for 5 s: gliv redraws only on events), then SIGINT to crlaunch; the
# servers must have lasted and the wall image must be the direct picture.
through() {
  local name=$1 config=$2 glob=$3 n shown="" rc=124 pid last="" quiet=0
  say "gliv through crlaunch $(basename "$config")"
  set -m
  "$TESSERA_CRLAUNCH" "$config" --out "$PWD/$name" -- "${GLIV[@]}" >"$name.out" 2>"$name.err" \
    </dev/null &
  pid=$!
  set +m
  it_pids+=("$pid")
  for _ in $(seq 1200); do
    kill -0 "$pid" 2>/dev/null || break
    n=$(find "$name/frames" -name "$glob" 2>/dev/null | wc -l)
    # The frame before the newest: written whole.
    if [ -z "$shown" ] && [ "$n" -ge 2 ] && [ "$n" != "$last" ] &&
      frame_image "$name" "$config" $((n - 2)) "$name-now.png" && shows_image "$name-now.png"; then
      shown=$n
    fi
    [ -n "$shown" ] && [ "$n" -ge $((shown + 2)) ] && break
    if [ "$n" = "$last" ]; then quiet=$((quiet + 1)); else quiet=0; fi
    last=$n
    [ -n "$shown" ] && [ "$quiet" -ge 25 ] && break
    sleep 0.2
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -INT "$pid"
    for _ in $(seq 600); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid"
  fi
  wait "$pid"
  rc=$?
  say "$name: $(find "$name/frames" -name "$glob" 2>/dev/null | wc -l) frames, crlaunch returned $rc"
  # gliv does not catch SIGINT: it ends by it (130); anything else means it ended by itself.
  [ "$rc" = 130 ] || { soft_fail "$name: crlaunch returned $rc, expected 130 (SIGINT)"; show_tail "$name.err"; }
  [ -n "$shown" ] || soft_fail "$name: no frame showed the image"
  if grep -E "ended during the run|no reply from" "$name.err"; then
    soft_fail "$name: a server died or the program lost one (above; $name.err)"
  fi
  local log
  for log in "$name"/logs/*.log; do
    [ -e "$log" ] || continue
    if grep -E "AddressSanitizer|runtime error|malloc\(\)|free\(\)|corrupt|Segmentation" "$log"; then
      soft_fail "$name: $log reports memory trouble (above)"
    fi
  done
  if [ -e "$name/wall.png" ]; then
    same_image direct.png "$name/wall.png" --diff "diff-$name.png"
  else
    soft_fail "$name: crlaunch wrote no $name/wall.png"
    show_tail "$name.err"
  fi
}

through one "$conf/one-server.toml" 'frame-w1-*.png'
through wall "$conf/wall-2x2.toml" 'frame-tile0-*.png'
no_leftovers "gliv"
finish
