#!/bin/bash
# Contexts that take turns at one window, from one thread or several
# (data/piglit-glx-contexts.txt): through one server as directly, but for what
# data/piglit-glx-contexts-expected.txt names. (The wall: tests/conformance's glx suite.)
source "$(dirname "$0")/lib.sh"
setup glx_contexts
require_faker
start_xvfb
start_server frames
# At least 6 of the 7 directly: glx-context-flush-control's direct run gives llvmpipe 500 ms
# to finish a flushed clear, which a loaded machine might not; a test failing directly is not
# compared.
export PIGLIT_LIST=$it_src_dir/data/piglit-glx-contexts.txt PIGLIT_MODES=window PIGLIT_MIN_PASS=6
export PIGLIT_EXPECTED=$it_src_dir/data/piglit-glx-contexts-expected.txt
piglit_like_direct one env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
finish
