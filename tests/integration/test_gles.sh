#!/bin/bash
# OpenGL ES programs through GLX: piglit's ES tests (data/piglit-gles.txt) ask
# glXCreateContextAttribsARB for GLX_CONTEXT_ES2_PROFILE_BIT_EXT, which Tessera offers
# (GLX_EXT_create_context_es2_profile) when its servers make ES contexts (the egl backend,
# the auto backend's choice for them), and find their functions in libGLESv2, which the
# faker's dlopen hands itself for. Every test that passes directly passes through one
# server, and through a 2x2 wall but for data/piglit-gles-wall-expected.txt.
source "$(dirname "$0")/lib.sh"
setup gles
require_faker
start_xvfb
start_server frames
start_wall tiles 4
export PIGLIT_LIST=$it_src_dir/data/piglit-gles.txt PIGLIT_MODES=fbo PIGLIT_MIN_PASS=20
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
PIGLIT_EXPECTED=$it_src_dir/data/piglit-gles-wall-expected.txt \
  piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
