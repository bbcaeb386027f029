#!/bin/bash
# glXQueryDrawable as GLX answers it (piglit's glx-query-drawable, data/piglit-glx-query.txt):
# the size and FBConfig id of windows, GLX windows, GLX pixmaps and pbuffers, a pbuffer's
# GLX_PRESERVED_CONTENTS, and GLXBadDrawable (through the program's X error handler,
# numbered from the display's GLX error base) for drawable 0, through one server and a 2x2
# wall as directly (data/piglit-glx-query-expected.txt lists none that differ).
source "$(dirname "$0")/lib.sh"
setup glx_query
require_faker
start_xvfb
start_server frames
start_wall tiles 4
export PIGLIT_LIST=$it_src_dir/data/piglit-glx-query.txt PIGLIT_MODES=window PIGLIT_MIN_PASS=14
export PIGLIT_EXPECTED=$it_src_dir/data/piglit-glx-query-expected.txt
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
