#!/bin/bash
# One server with a memory cap of 64 MiB a client (crserver --client-memory-mb). One program
# asks for more than that in textures, a buffer and a glReadPixels (tessera-memory-cap), and
# must get GL_OUT_OF_MEMORY for each and nothing worse: the deleted textures' memory comes
# back, and its GL draws on. Another program draws throughout and must see every frame, its
# last one equal to its direct run. The server must log why it refused, and live on.
source "$(dirname "$0")/lib.sh"
setup memory_cap
HOG=$(dirname "$TESSERA_TESTDRAW")/tessera-memory-cap
require_file "$HOG"
require_faker
start_xvfb
FRAMES=120
CAP=64

"$TESSERA_TESTDRAW" --out direct.png --frames $FRAMES >direct.log 2>&1
check_exit $? ok "testdraw directly" || fail "the direct run failed"

mkdir -p frames
start_crserver server --client-memory-mb $CAP --options "render.frame_dir=$PWD/frames"
server=$SERVER_PID

LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack CR_SPU_OPTIONS="pack.server=$ADDR" \
  "$TESSERA_TESTDRAW" --out through.png --frames $FRAMES >through.log 2>&1 &
drawer=$!
it_pids+=("$drawer")
# The drawing program's window is the server's first (frames/frame-w1-*) once it has shown a
# frame; a hang catcher only.
for _ in $(seq 600); do
  [ -e frames/frame-w1-000000.png ] && break
  kill -0 "$drawer" 2>/dev/null || break
  sleep 0.1
done

LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack CR_SPU_OPTIONS="pack.server=$ADDR" \
  "$HOG" --cap-mb $CAP --frames 5 >hog.log 2>&1
check_exit $? ok "tessera-memory-cap through the server" || show_tail hog.log
cat hog.log

wait "$drawer"
check_exit $? ok "testdraw through the server meanwhile" || show_tail through.log

grep -q "glTexImage2D: GL_OUT_OF_MEMORY" server.log ||
  soft_fail "the server did not say why it refused a texture"
grep -q "glBufferData: GL_OUT_OF_MEMORY" server.log ||
  soft_fail "the server did not say why it refused a buffer"
grep -q "over the client's memory cap" server.log ||
  soft_fail "the server did not say why it refused a glReadPixels"

every_frame frames $FRAMES "the drawing program"
same_image direct.png through.png --diff diff-through.png
kill -0 "$server" 2>/dev/null || { show_tail server.log; fail "the server died"; }
finish
