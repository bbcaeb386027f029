#!/bin/bash
# EGL programs on X11 through the faker's EGL (dispatch/faker/faker_egl.cpp: EGL emulated
# on the faker's GLX), none of them written here:
# - es2_info through one server and the wall: exit 0, and the GL strings are an ES
#   context's of the servers', as directly (GL_VERSION, GL_RENDERER);
# - eglinfo through one server: exit 0, the X11 platform with window configs for OpenGL
#   and ES, and no crash on the platforms Tessera does not serve (EGL_NO_DISPLAY);
# - es2gears_x11 through one server for 5 frames (CR_FRAMES): exit 0, and the server's
#   frames change from the first to the last (the gears are drawn and turn);
# - xscreensaver's gears and glknots hacks through one server and the wall;
# - glmark2-es2 --validate in a window and off-screen through one server and through the
#   wall: every scene's validation as directly.
source "$(dirname "$0")/lib.sh"
setup egl
require_faker
require_cmd es2_info eglinfo es2gears_x11 glmark2-es2
XSCREENSAVER=/usr/libexec/xscreensaver
require_file "$XSCREENSAVER/gears" "$XSCREENSAVER/glknots"
start_xvfb
start_server frames
start_wall tiles 4
faked pack "pack.server=$ADDR"
one=("${FAKED[@]}")
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
wall=("${FAKED[@]}")

timeout -k 5 120 es2_info >info-direct.out 2>info-direct.err
check_exit $? ok "es2_info directly" || show_tail info-direct.err
for how in one wall; do
  declare -n via=$how
  timeout -k 5 120 "${via[@]}" es2_info >"info-$how.out" 2>"info-$how.err"
  check_exit $? ok "es2_info through $how" || show_tail "info-$how.err"
  check_faker_stderr "info-$how.err"
  expect_lines "info-$how.out" '^EGL_VENDOR: Tessera' '^GL_VERSION: OpenGL ES 3'
  for key in GL_VERSION GL_RENDERER GL_SHADING_LANGUAGE_VERSION; do
    d=$(grep "^$key:" info-direct.out)
    t=$(grep "^$key:" "info-$how.out")
    [ "$d" = "$t" ] || soft_fail "es2_info through $how says '$t', directly '$d'"
  done
done

timeout -k 5 120 "${one[@]}" eglinfo >eglinfo.out 2>eglinfo.err
check_exit $? ok "eglinfo through one server" || show_tail eglinfo.err
check_faker_stderr eglinfo.err
expect_lines eglinfo.out '^X11 platform:' '^EGL client APIs: OpenGL OpenGL_ES' \
  '^0x01 .* y  y  y .* win'

timeout -k 5 120 env CR_FRAMES=5 "${one[@]}" es2gears_x11 >gears.out 2>gears.err
check_exit $? ok "es2gears_x11 through one server" || show_tail gears.err
check_faker_stderr gears.err
first=frames/frame-w1-000000.png last=frames/frame-w1-000004.png
if [ -e "$first" ] && [ -e "$last" ]; then
  cmp=$("$TESSERA_IMGCMP" "$first" "$last" --tol 0 --max-bad 0 2>&1) &&
    soft_fail "es2gears' first and fifth frames are the same picture (nothing drawn?)"
  say "es2gears: the fifth frame differs from the first ($cmp)"
else
  soft_fail "es2gears: the server wrote no frames 0 and 4"
fi

# xscreensaver 6's GL hacks draw through EGL (their own glX* functions are shims on it). They
# are random and timed, so no direct picture to compare with: each runs 10 frames, exits 0
# and says nothing through the faker, and through one server its frames change.
for hack in gears glknots; do
  rm -rf frames && mkdir frames
  timeout -k 5 120 env CR_FRAMES=10 "${one[@]}" "$XSCREENSAVER/$hack" >"$hack-one.out" 2>&1
  check_exit $? ok "xscreensaver $hack through one server" || show_tail "$hack-one.out"
  check_faker_stderr "$hack-one.out"
  for _ in $(seq 100); do
    [ -e frames/frame-w1-000009.png ] && break
    sleep 0.1
  done
  if [ -e frames/frame-w1-000000.png ] && [ -e frames/frame-w1-000009.png ]; then
    "$TESSERA_IMGCMP" frames/frame-w1-000000.png frames/frame-w1-000009.png --tol 0 \
      --max-bad 0 >/dev/null 2>&1 && soft_fail "xscreensaver $hack: frames 0 and 9 are the same"
  else
    soft_fail "xscreensaver $hack: the server wrote no frames 0 and 9"
  fi
  timeout -k 5 120 env CR_FRAMES=10 "${wall[@]}" "$XSCREENSAVER/$hack" >"$hack-wall.out" 2>&1
  check_exit $? ok "xscreensaver $hack on the wall" || show_tail "$hack-wall.out"
  check_faker_stderr "$hack-wall.out"
done

GLMARK2=glmark2-es2 glmark2_like_direct one "${one[@]}"
GLMARK2=glmark2-es2 glmark2_like_direct wall "${wall[@]}"
finish
