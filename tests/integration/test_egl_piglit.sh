#!/bin/bash
# piglit's EGL tests on its x11_egl platform (data/piglit-egl.txt): window and pbuffer
# surfaces, surface queries, surfaceless contexts (the servers' stand-in windows; the first
# real window sets the viewport), EGL_KHR_create_context's attribute, flag and profile checks,
# and the client extension lists, through one server and a 2x2 wall as
# directly.
source "$(dirname "$0")/lib.sh"
setup egl_piglit
require_faker
start_xvfb
start_server frames
start_wall tiles 4
export PIGLIT_PLATFORM=x11_egl
export PIGLIT_LIST=$it_src_dir/data/piglit-egl.txt PIGLIT_MODES=window PIGLIT_MIN_PASS=13
export PIGLIT_EXPECTED=$it_src_dir/data/piglit-egl-expected.txt
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
