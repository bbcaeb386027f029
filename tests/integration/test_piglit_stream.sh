#!/bin/bash
# The public piglit list through one crserver (pack -> tcp -> crserver -> OSMesa), in both
# modes: every test that passes directly passes through the stream.
source "$(dirname "$0")/lib.sh"
setup piglit_stream
require_faker
start_xvfb
start_server frames
piglit_like_direct stream env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=pack \
  "CR_SPU_OPTIONS=pack.server=$ADDR"
finish
