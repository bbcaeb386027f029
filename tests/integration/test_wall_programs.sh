#!/bin/bash
# Real programs on a 2x2 wall of crservers, through tilesort:
#  - tessera-wallscene (3D texture, a GLSL program that reads gl_FragCoord, with a bounds
#    hint, buffer object, nested lists) spread over the window: the assembled wall equals
#    direct exactly (flat colours).
#  - the same scene placed inside one tile: the other three servers receive no geometry,
#    texture, list or buffer bytes (tilesort's per-tile counters, stats_file).
#  - glretrace of a recorded glxgears trace: every frame the program reads back equals the
#    direct replay (frame 0 excepted, which differs between two direct replays too), and so
#    does the wall assembled from the servers' tiles for the last frame, within 1 per colour
#    channel, and up to 2 pixels per frame beyond that: glxgears is smooth-shaded, and
#    llvmpipe's interpolation and sub-pixel snapping can round differently when the viewport
#    origin moves by a tile's offset (150 here). Seen over repeated runs, whose recorded
#    angles differ: one pixel off by 1 in one of 29 frames, and in some recordings one edge
#    pixel of one frame off by up to 27.
#  - glmark2 --validate, in a window and off-screen: the same results as directly.
source "$(dirname "$0")/lib.sh"
setup wall_programs
require_cmd apitrace glretrace glxgears glmark2 python3
WALLSCENE=$(dirname "$TESSERA_TESTDRAW")/tessera-wallscene
require_file "$WALLSCENE" "$TESSERA_CRWALL" "$TESSERA_IMGCMP"
require_faker
start_xvfb
start_wall tiles 4
T="0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/3:128,128,128,128"

# The wall scene, spread and in one corner.
timeout -k 5 100 "$WALLSCENE" --frames 3 --out direct-scene.png >scene.out 2>&1
check_exit $? ok "direct tessera-wallscene" || show_tail scene.out
for place in spread corner; do
  faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=$T;tilesort.stats_file=$PWD/$place.json"
  timeout -k 5 150 "${FAKED[@]}" "$WALLSCENE" --place "$place" --bbox-hint --frames 3 \
    --out "$place.read.png" >"$place.out" 2>"$place.err"
  check_exit $? ok "tessera-wallscene --place $place on the wall" || show_tail "$place.err"
  check_faker_stderr "$place.err"
done
wait_tiles tiles 4 2 || soft_fail "not every tile wrote frame 2"
"$TESSERA_CRWALL" --tiles "$T" --dir tiles --frame 2 --out corner-wall.png >/dev/null 2>&1 ||
  soft_fail "crwall failed"
same_image direct-scene.png spread.read.png --diff diff-spread.png &&
  say "wall scene, spread: the wall equals direct"
same_image corner.read.png corner-wall.png && say "wall scene, corner: crwall equals the program's read"
python3 - corner.json spread.json <<'PY' || soft_fail "per-tile counters are not as expected"
import json, sys
corner = json.load(open(sys.argv[1]))["tiles"]
spread = json.load(open(sys.argv[2]))["tiles"]
kinds = ["geometry_bytes", "texture_bytes", "list_bytes", "buffer_bytes"]
ok = True
for t in corner:
    # Tile 2 is the bottom-left one, where the whole corner scene is.
    sent = {k: t[k] for k in kinds}
    if t["tile"] == 2:
        if not all(v > 0 for v in sent.values()):
            print("tile 2 should have received every kind:", sent); ok = False
    elif any(sent.values()):
        print(f"tile {t['tile']} received bytes for a scene outside it:", sent); ok = False
for t in spread:
    if t["geometry_bytes"] == 0 or t["texture_bytes"] == 0:
        print(f"spread scene: tile {t['tile']} got no geometry or textures:", t); ok = False
print("corner scene, bytes per tile:", [{k: t[k] for k in kinds} for t in corner])
sys.exit(0 if ok else 1)
PY

# glretrace of glxgears.
say "recording glxgears"
timeout -k 5 3 apitrace trace -o g.trace glxgears >trace.log 2>&1
apitrace trim --frames=0-29 -o g30.trace g.trace >trim.log 2>&1 || fail "apitrace trim failed"
mkdir -p direct wall gears
timeout -k 5 150 glretrace -s direct/ g30.trace >direct.log 2>&1
check_exit $? ok "glretrace direct" || show_tail direct.log
start_wall gears 4
G=grid:2x2  # the tiles follow glretrace's window, whatever size the trace gives it
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=$G"
timeout -k 5 300 "${FAKED[@]}" glretrace -s wall/ g30.trace >wall.log 2>&1
check_exit $? ok "glretrace on the wall" || show_tail wall.log
check_faker_stderr wall.log
frames=($(ls direct))
n=0
for f in "${frames[@]:1}"; do
  same_image "direct/$f" "wall/$f" --tol 1 --max-bad 2 --diff "diff-$f" && n=$((n + 1))
done
say "glretrace: $n of $((${#frames[@]} - 1)) frames equal direct"
last=$((${#frames[@]} - 1))
if wait_tiles gears 4 "$last"; then
  size=$(python3 -c "import struct,sys; d=open(sys.argv[1],'rb').read(24); print(*struct.unpack('>II', d[16:24]))" "direct/${frames[$last]}")
  read -r w h <<<"$size"
  hw=$((w / 2)) hh=$((h / 2))
  "$TESSERA_CRWALL" --tiles "0:0,0,$hw,$hh/1:$hw,0,$((w - hw)),$hh/2:0,$hh,$hw,$((h - hh))/3:$hw,$hh,$((w - hw)),$((h - hh))" \
    --dir gears --frame "$last" --out gears-wall.png >/dev/null 2>&1
  same_image "direct/${frames[$last]}" gears-wall.png --tol 1 --max-bad 2 --diff diff-gears-wall.png &&
    say "glretrace: the assembled wall of the last frame equals direct"
else
  soft_fail "glretrace: the tiles did not all write frame $last"
fi

# glmark2 --validate, window and off-screen.
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=0:0,0,400,300/1:400,0,400,300/2:0,300,400,300/3:400,300,400,300"
glmark2_like_direct wall "${FAKED[@]}"
finish
