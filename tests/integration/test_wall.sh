#!/bin/bash
# Sort-first on walls of real crservers: tessera-testdraw (immediate mode, client arrays,
# buffer objects, nested display lists, a 2D texture, depth, blending, scissor, DrawPixels,
# Bitmap, and its own glReadPixels of the result) runs unmodified through tilesort, and the
# wall assembled from the servers' tile frames by crwall must equal the program's direct
# image. Tolerance: 1 per colour channel, no pixel's coverage. llvmpipe interpolates colour
# from the viewport origin, so moving the origin (which is how a server draws its tile) can
# round a smooth-shaded value the other way; measured here, a 2x2 split of this scene
# differs from direct in 54 of 65,536 pixels, each by 1. A wall of one tile draws exactly.
# The program's own glReadPixels is gathered from the tiles and must equal the wall exactly.
source "$(dirname "$0")/lib.sh"
setup wall
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER" "$TESSERA_CRWALL"
require_faker
start_xvfb

timeout -k 5 100 "$TESSERA_TESTDRAW" --size 256x256 --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out
timeout -k 5 100 "$TESSERA_TESTDRAW" --size 256x256 --frames 4 --out direct4.png >direct4.out 2>&1
check_exit $? ok "direct tessera-testdraw, 4 frames" || show_tail direct4.out

# wall NAME SERVERS TILES TOLERANCE [OPTIONS [FRAMES]]: one run of tessera-testdraw on a
# wall, with more tilesort OPTIONS (";opt=value...") if given; the last frame is compared.
wall() {
  local name=$1 nservers=$2 tiles=$3 tol=$4 extra=${5:-} frames=${6:-1} ntiles
  ntiles=$(echo "$tiles" | tr '/' '\n' | wc -l)
  start_wall "$name" "$nservers"
  faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=$tiles;tilesort.stats_file=$PWD/$name.stats$extra"
  timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --size 256x256 --frames "$frames" \
    --out "$name.read.png" >"$name.out" 2>"$name.err"
  check_exit $? ok "tessera-testdraw on wall $name" || { show_tail "$name.err"; return; }
  check_faker_stderr "$name.err"
  if ! wait_tiles "$name" "$ntiles" $((frames - 1)); then
    soft_fail "wall $name: not every tile wrote frame $((frames - 1))"
    ls "$name"
    return
  fi
  "$TESSERA_CRWALL" --tiles "$tiles" --dir "$name" --frame $((frames - 1)) --out "$name.png" >"$name.crwall" 2>&1 ||
    { soft_fail "crwall for $name failed: $(cat "$name.crwall")"; return; }
  same_image direct.png "$name.png" --tol "$tol" --diff "diff-$name.png" &&
    say "wall $name ($ntiles tiles on $nservers servers) equals direct (tolerance $tol)"
  same_image "$name.png" "$name.read.png" --diff "diff-$name-read.png" &&
    say "wall $name: the program's glReadPixels sees the wall"
}

wall one 1 "0:0,0,256,256" 0
wall two-by-one 2 "0:0,0,128,256/1:128,0,128,256" 1
wall two-by-two 4 "0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/3:128,128,128,128" 1
# Uneven tiles, 3x2.
wall three-by-two 6 "0:0,0,100,140/1:100,0,80,140/2:180,0,76,140/3:0,140,100,116/4:100,140,80,116/5:180,140,76,116" 1
# Two tiles on one server (server 0 shows the top-left and the bottom-right tile).
wall shared 3 "0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/0:128,128,128,128" 1
# The other bucketing modes, and pipelined swaps (4 frames, 2 in flight), give the same wall.
Q="0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/3:128,128,128,128"
wall grid 4 "$Q" 1 ";tilesort.bucket=uniform_grid"
wall broadcast 4 "$Q" 1 ";tilesort.bucket=broadcast"
# Tiles of a 512x512 mural that follow the 256x256 window (follow_window): each keeps its
# quarter, drawn 1:1; crwall finds the window size from the tiles' images.
wall follow 4 "0:0,0,256,256/1:256,0,256,256/2:0,256,256,256/3:256,256,256,256" 1 ";tilesort.follow_window=true"
cp direct4.png direct.png
wall pipelined 4 "$Q" 1 ";tilesort.swap=pipelined;tilesort.frames_ahead=2" 4
# Broadcast sends every tile the geometry that test_all_tiles sorts.
python3 - two-by-two.stats broadcast.stats <<'PY' || soft_fail "broadcast should send more geometry than sorting"
import json, sys
sorted_, bcast = (sum(t["geometry_bytes"] for t in json.load(open(f))["tiles"]) for f in sys.argv[1:])
print(f"geometry bytes to all tiles: sorted {sorted_}, broadcast {bcast}")
sys.exit(0 if bcast > sorted_ else 1)
PY

finish
