#!/bin/bash
# piglit tests of what GL 3.x programs lean on (data/piglit-modern.txt: sync objects,
# instanced and base-vertex draws, uniform blocks, transform feedback, core-profile GLSL)
# through one crserver and through a 2x2 wall: every test that passes directly passes
# through both. They render to an FBO (-fbo), as piglit runs them by default. Then the
# core-profile tests of data/piglit-core.txt the same two ways: the servers' default render
# backend (auto) makes their core contexts with EGL, the rest with OSMesa.
source "$(dirname "$0")/lib.sh"
setup piglit_modern
require_faker
start_xvfb
start_server frames
start_wall tiles 4
export PIGLIT_LIST=$it_src_dir/data/piglit-modern.txt PIGLIT_MODES=fbo PIGLIT_MIN_PASS=25
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
export PIGLIT_LIST=$it_src_dir/data/piglit-core.txt PIGLIT_MIN_PASS=22
piglit_like_direct core-one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
piglit_like_direct core-wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
