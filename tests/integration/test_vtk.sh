#!/bin/bash
# A GL 3.2 core-profile scientific program, unmodified: VTK 9 (Debian python3-vtk9) through
# GLX, with its surface renderer (contour, normals, lighting, an outline), its GPU volume ray
# caster (3D texture, GLSL ray casting, framebuffer objects) and vtkWindowToImageFilter's
# read-back. The picture VTK itself writes must come out as it does directly: through one
# crserver exactly, through a 2x2 wall (tilesort, grid tiles) within llvmpipe's rounding of
# smooth shading when the viewport origin moves; and the servers must not drop the stream.
source "$(dirname "$0")/lib.sh"
setup vtk
require_file "$TESSERA_CRSERVER" "$TESSERA_IMGCMP"
require_faker
/usr/bin/python3 -c 'import vtk' 2>/dev/null || skip "python3-vtk9 is not installed"
start_xvfb
scene=$it_src_dir/../programs/vtk/vtk_scene.py

for s in surface volume both; do
  timeout -k 5 600 /usr/bin/python3 "$scene" $s "direct-$s.png" >"direct-$s.out" 2>&1
  check_exit $? ok "vtk $s directly" || show_tail "direct-$s.out"
done

start_server one
faked pack "pack.server=$ADDR"
for s in surface volume both; do
  timeout -k 5 600 "${FAKED[@]}" /usr/bin/python3 "$scene" $s "one-$s.png" >"one-$s.out" 2>&1
  check_exit $? ok "vtk $s through one server" || show_tail "one-$s.out"
  check_faker_stderr "one-$s.out"
  same_image "direct-$s.png" "one-$s.png" --diff "diff-one-$s.png"
done
grep -E 'malformed|disconnecting' one.log && soft_fail "the server dropped VTK's stream"

start_wall wall 4
for s in surface volume both; do
  timeout -k 5 600 env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
    "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2" \
    /usr/bin/python3 "$scene" $s "wall-$s.png" >"wall-$s.out" 2>&1
  check_exit $? ok "vtk $s through the 2x2 wall" || show_tail "wall-$s.out"
  check_faker_stderr "wall-$s.out"
  # llvmpipe rounds a smooth-shaded colour by 1 when the viewport origin moves.
  same_image "direct-$s.png" "wall-$s.png" --tol 1 --diff "diff-wall-$s.png"
done
grep -E 'malformed|disconnecting' wall.s*.log && soft_fail "a server dropped VTK's stream"
finish
