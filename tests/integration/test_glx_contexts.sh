#!/bin/bash
# Contexts that take turns at one window, from one thread or several
# (data/piglit-glx-contexts.txt): through one server and through a 2x2 wall as directly, but
# for what data/piglit-glx-contexts-expected.txt names. Through the wall the threads take
# turns at tilesort (spu/tilesort/thread_turns.h) and each share group has its names.
source "$(dirname "$0")/lib.sh"
setup glx_contexts
require_faker
start_xvfb
start_server frames
start_wall tiles 4
# At least 8 of the 9 directly: glx-context-flush-control's direct run gives llvmpipe 500 ms
# to finish a flushed clear, which a loaded machine might not; a test failing directly is not
# compared.
export PIGLIT_LIST=$it_src_dir/data/piglit-glx-contexts.txt PIGLIT_MODES=window PIGLIT_MIN_PASS=8
export PIGLIT_EXPECTED=$it_src_dir/data/piglit-glx-contexts-expected.txt
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
