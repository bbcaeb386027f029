#!/bin/bash
# Multisample windows: a program that asks glXChooseFBConfig for GLX_SAMPLES 4 gets a window
# the server draws multisampled (the auto backend gives such contexts to egl, whose window
# FBO has multisample buffers of the context's own, resolved into the window's images).
# - tessera-testdraw --samples 4 through one server: GL_SAMPLES says 4 (the program checks),
#   and the picture is the single-sample one antialiased: polygon edges blend, so between
#   1,000 and 5,000 of its 65,536 pixels differ from the single-sample run through the same
#   server (measured: 2,402), the rest are equal. Direct rendering is no reference here:
#   under Xvfb, Mesa's GLX multisample visuals were measured to draw edges aliased.
# - the server's frame equals the program's own glReadPixels (both resolve the samples);
# - through a 2x2 wall the assembled tiles equal the one-server picture (tolerance 1, as in
#   test_wall.sh) and the program's glReadPixels sees the wall;
# - piglit's depth/stencil tests of a multisample default framebuffer
#   (data/piglit-multisample.txt) pass through one server as they do directly, and through
#   the wall but for the copies between tiles (data/piglit-multisample-wall-expected.txt).
source "$(dirname "$0")/lib.sh"
setup multisample
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER" "$TESSERA_CRWALL"
require_faker
start_xvfb
# A server each, so that each run's frame has a directory of its own.
for kind in ss ms; do
  start_server "frames-$kind"
  args=(--fbconfig)
  [ $kind = ms ] && args=(--samples 4)
  faked pack "pack.server=$ADDR"
  timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --size 256x256 "${args[@]}" \
    --out "one-$kind.png" >"one-$kind.out" 2>"one-$kind.err"
  check_exit $? ok "tessera-testdraw ${args[*]} through one server" || show_tail "one-$kind.err"
  check_faker_stderr "one-$kind.err"
done
if [ -e one-ss.png ] && [ -e one-ms.png ]; then
  cmp=$("$TESSERA_IMGCMP" one-ss.png one-ms.png --tol 0 --max-bad 65536 2>&1)
  bad=$(echo "$cmp" | sed -n 's/.* bad=\([0-9]*\) .*/\1/p')
  if [ -n "$bad" ] && [ "$bad" -ge 1000 ] && [ "$bad" -le 5000 ]; then
    say "multisample picture: $bad pixels (its edges) differ from single-sample"
  else
    soft_fail "multisample vs single-sample picture: $cmp (want 1000 to 5000 pixels to differ)"
  fi
fi
for _ in $(seq 200); do
  [ -e frames-ms/frame-w1-000000.png ] && break
  sleep 0.1
done
if [ -e frames-ms/frame-w1-000000.png ]; then
  same_image one-ms.png frames-ms/frame-w1-000000.png --diff diff-one-frame.png &&
    say "the server's multisample frame equals the program's glReadPixels"
else
  soft_fail "the server wrote no frame of the multisample run"
fi

start_wall tiles 4
Q="0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/3:128,128,128,128"
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=$Q"
timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --size 256x256 --samples 4 \
  --out wall-ms.read.png >wall-ms.out 2>wall-ms.err
check_exit $? ok "tessera-testdraw --samples 4 on a 2x2 wall" || show_tail wall-ms.err
check_faker_stderr wall-ms.err
if wait_tiles tiles 4 0; then
  "$TESSERA_CRWALL" --tiles "$Q" --dir tiles --frame 0 --out wall-ms.png >wall.crwall 2>&1 ||
    soft_fail "crwall failed: $(cat wall.crwall)"
  same_image one-ms.png wall-ms.png --tol 1 --diff diff-wall.png &&
    say "the multisample wall equals the one-server picture (tolerance 1)"
  same_image wall-ms.png wall-ms.read.png --diff diff-wall-read.png &&
    say "the program's glReadPixels sees the multisample wall"
else
  soft_fail "not every tile wrote frame 0"
fi

export PIGLIT_LIST=$it_src_dir/data/piglit-multisample.txt PIGLIT_MODES=window PIGLIT_MIN_PASS=13
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
PIGLIT_EXPECTED=$it_src_dir/data/piglit-multisample-wall-expected.txt \
  piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
