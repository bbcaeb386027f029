#!/bin/bash
# GLX pixmaps (tessera-glx-pixmap): a program draws depth-tested quads into a GLX pixmap and
# reads the X pixmap back with XGetImage. Through one server the X pixmap's picture equals
# the direct run's exactly, through the 2x2 wall within 1 per channel, for each way a
# program says the picture is done (glFinish, glXWaitGL, glFlush, a swap, letting go of the
# pixmap) and for both ways of making one (glXCreateGLXPixmap, glXCreatePixmap with a
# GLX_PIXMAP_BIT FBConfig), and for a double-buffered visual's pixmap at a swap (where Mesa
# fills it), and for an EGL pixmap surface (eglWaitClient), which equals the direct GLX
# picture: directly, Mesa 22.3's EGL leaves an X pixmap surface black (measured on Debian 12
# under Xvfb, with glFinish and with GL_FRONT alike), so it is no reference. The program itself checks glXQueryDrawable's size and that a
# swap of the pixmap changes no pixel.
source "$(dirname "$0")/lib.sh"
setup glx_pixmap
PIXMAP=$(dirname "$TESSERA_TESTDRAW")/tessera-glx-pixmap
require_file "$PIXMAP" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER"
require_faker
start_xvfb

cases="finish waitgl flush swap release"
# run NAME MODE [ENV...]: every case, its picture as NAME-CASE(-fb).png.
run() {
  local name=$1 done_how
  shift
  for done_how in $cases; do
    timeout -k 5 60 "$@" "$PIXMAP" --done "$done_how" --out "$name-$done_how.png" \
      >"$name-$done_how.out" 2>&1
    check_exit $? ok "$name --done $done_how" || show_tail "$name-$done_how.out"
  done
  timeout -k 5 60 "$@" "$PIXMAP" --fbconfig --out "$name-fb.png" >"$name-fb.out" 2>&1
  check_exit $? ok "$name --fbconfig" || show_tail "$name-fb.out"
  timeout -k 5 60 "$@" "$PIXMAP" --double --done swap --out "$name-double.png" \
    >"$name-double.out" 2>&1
  check_exit $? ok "$name --double --done swap" || show_tail "$name-double.out"
  timeout -k 5 60 "$@" "$PIXMAP" --egl --out "$name-egl.png" >"$name-egl.out" 2>&1
  check_exit $? ok "$name --egl" || show_tail "$name-egl.out"
}

say "directly"
run direct
[ -e direct-finish.png ] || fail "no picture directly"

start_server one
faked pack "pack.server=$ADDR"
say "through one server"
run one "${FAKED[@]}"
for c in $cases fb double egl; do
  same_image "direct-${c/egl/finish}.png" "one-$c.png" --diff "diff-one-$c.png" &&
    say "one server, $c: the X pixmap equals direct"
  check_faker_stderr "one-$c.out"
done

start_wall wall 4
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
say "through the 2x2 wall"
run wall "${FAKED[@]}"
for c in $cases fb double egl; do
  same_image "direct-${c/egl/finish}.png" "wall-$c.png" --tol 1 --diff "diff-wall-$c.png" &&
    say "wall, $c: the X pixmap equals direct within 1"
  check_faker_stderr "wall-$c.out"
done
finish
