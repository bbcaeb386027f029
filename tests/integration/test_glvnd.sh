#!/bin/bash
# The faker as a glvnd vendor library (dispatch/faker/faker_glvnd.cpp), with no LD_PRELOAD:
# - tessera-glvnd-probe, linked only to libOpenGL + libGLX, through the GLX vendor
#   (__GLX_VENDOR_LIBRARY_NAME=tessera): its own glReadPixels and the server's frame are the
#   direct picture;
# - the probe taking its GL from dlopen of libGL.so.1 by full path: LD_PRELOAD does not catch
#   it (the server gets nothing, the program draws on Xvfb's GLX), the GLX vendor does;
# - es2_info and es2gears_x11 (mesa-utils) through the EGL vendor
#   (__EGL_VENDOR_LIBRARY_FILENAMES=build/lib/glvnd/egl_vendor.d/50_tessera.json): Tessera's
#   EGL answers, and the gears reach the server.
source "$(dirname "$0")/lib.sh"
setup glvnd
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
PROBE=${TESSERA_GLVND_PROBE:-$TESSERA_BUILD_DIR/bin/tessera-glvnd-probe}
GLVND_DIR=$TESSERA_BUILD_DIR/lib/glvnd
EGL_JSON=$GLVND_DIR/egl_vendor.d/50_tessera.json
SYSTEM_GL=${TESSERA_SYSTEM_GL:-/usr/lib/x86_64-linux-gnu/libGL.so.1}
require_cmd es2_info es2gears_x11
require_file "$TESSERA_CRSERVER" "$PROBE" "$GLVND_DIR/libGLX_tessera.so.0" \
  "$GLVND_DIR/libEGL_tessera.so.0" "$EGL_JSON" "$SYSTEM_GL"
require_faker
start_xvfb

# The program is linked as it says: libOpenGL and libGLX, never libGL.
if ldd "$PROBE" | grep -q 'libGL\.so'; then fail "$PROBE needs libGL.so: $(ldd "$PROBE")"; fi

# vendor NAME: sets VENDOR to an env(1) prefix that runs a program through the GLX and EGL
# vendors to a new server NAME (no LD_PRELOAD of the faker; in a sanitizer build the
# sanitizer's runtime alone, which a program we did not build needs before the vendor library
# that links it).
vendor() {
  start_server "$1"
  local preload=(-u LD_PRELOAD)
  [ -n "${TESSERA_SANITIZER_RT:-}" ] && preload=("LD_PRELOAD=$TESSERA_SANITIZER_RT")
  VENDOR=(env "${preload[@]}" "__GLX_VENDOR_LIBRARY_NAME=tessera" "LD_LIBRARY_PATH=$GLVND_DIR"
    "__EGL_VENDOR_LIBRARY_FILENAMES=$EGL_JSON" "CR_SPU_DIR=$TESSERA_SPU_DIR"
    "CR_SPU_CHAIN=pack" "CR_SPU_OPTIONS=pack.server=$ADDR")
}

# no_frames NAME WHAT: the server NAME received no frame (it has no window 1 frames).
no_frames() {
  [ -z "$(find "$1" -name 'frame-*.png' 2>/dev/null)" ] ||
    soft_fail "$2: the server got frames, expected none"
}

say "the probe directly"
timeout -k 5 120 "$PROBE" --out direct.png >direct.out 2>&1
check_exit $? ok "tessera-glvnd-probe directly" || show_tail direct.out

say "the probe through the GLX vendor"
vendor linked
timeout -k 5 120 "${VENDOR[@]}" "$PROBE" --out linked.png >linked.out 2>&1
check_exit $? ok "tessera-glvnd-probe through the GLX vendor" || show_tail linked.out
check_faker_stderr linked.out
expect_frame linked direct.png "tessera-glvnd-probe through the GLX vendor"
[ -e linked.png ] && same_image direct.png linked.png --diff diff-linked.png

say "the probe with libGL dlopened by full path, LD_PRELOAD"
start_server preload
faked pack "pack.server=$ADDR"
timeout -k 5 120 "${FAKED[@]}" "$PROBE" --dlopen "$SYSTEM_GL" --out preload.png >preload.out 2>&1
check_exit $? ok "tessera-glvnd-probe --dlopen with LD_PRELOAD" || show_tail preload.out
no_frames preload "LD_PRELOAD and a libGL dlopened by full path (not expected to be caught)"
[ -e preload.png ] && same_image direct.png preload.png --diff diff-preload.png

say "the probe with libGL dlopened by full path, the GLX vendor"
vendor opened
timeout -k 5 120 "${VENDOR[@]}" "$PROBE" --dlopen "$SYSTEM_GL" --out opened.png >opened.out 2>&1
check_exit $? ok "tessera-glvnd-probe --dlopen through the GLX vendor" || show_tail opened.out
check_faker_stderr opened.out
expect_frame opened direct.png "tessera-glvnd-probe --dlopen through the GLX vendor"

say "es2_info through the EGL vendor"
vendor es2info
timeout -k 5 120 "${VENDOR[@]}" es2_info >es2info.out 2>es2info.err
check_exit $? ok "es2_info through the EGL vendor" || show_tail es2info.err
check_faker_stderr es2info.err
expect_lines es2info.out '^EGL_VENDOR: Tessera' '^GL_VERSION: OpenGL ES 3'

say "es2gears_x11 through the EGL vendor, 5 frames"
vendor gears
timeout -k 5 120 "${VENDOR[@]}" CR_FRAMES=5 es2gears_x11 >gears.out 2>&1
check_exit $? ok "es2gears_x11 through the EGL vendor" || show_tail gears.out
check_faker_stderr gears.out
[ -e gears/frame-w1-000004.png ] || soft_fail "es2gears_x11 through the EGL vendor: no 5th frame"
if [ -e gears/frame-w1-000000.png ] && [ -e gears/frame-w1-000004.png ] &&
  "$TESSERA_IMGCMP" gears/frame-w1-000000.png gears/frame-w1-000004.png --tol 0 --max-bad 0 \
    >/dev/null 2>&1; then
  soft_fail "es2gears_x11 through the EGL vendor: the gears did not turn (frames 0 and 4 equal)"
fi

finish
