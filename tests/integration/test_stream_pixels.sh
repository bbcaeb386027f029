#!/bin/bash
# Pixel transfer through the stream: the full tessera-testdraw scene (textures with
# glTexImage2D/glTexSubImage2D, a 37-pixel-wide glDrawPixels image with unpack alignment 1,
# glBitmap, client vertex arrays, display lists) runs through the faker with CR_SPU_CHAIN=pack
# to a real crserver. Both the server's frame and the program's own --out PNG, which it reads
# back with glReadPixels (a round trip), must equal the direct run's PNG exactly.
source "$(dirname "$0")/lib.sh"
setup stream_pixels
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER"
require_faker
start_xvfb

start_server frames
timeout -k 5 100 "$TESSERA_TESTDRAW" --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw (full scene)" || show_tail direct.out

faked pack "pack.server=$ADDR"
timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --out stream.png >pack.out 2>pack.err
check_exit $? ok "tessera-testdraw (full scene) through the stream" || show_tail pack.err
check_faker_stderr pack.err
expect_frame frames direct.png "tessera-testdraw (full scene) through the stream"
# The program's own read-back: glReadPixels came back through the stream.
if [ -e stream.png ]; then
  same_image direct.png stream.png --diff diff-readback.png
else
  soft_fail "tessera-testdraw through the stream wrote no --out PNG"
fi
finish
