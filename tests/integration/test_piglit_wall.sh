#!/bin/bash
# The public piglit list through a 2x2 wall of crservers (tilesort), in both modes: every
# test that passes directly passes on the wall. piglit's windows have many sizes, so the
# tiles are a 2x2 grid of whatever window the test opens (tilesort.tiles=grid:2x2).
source "$(dirname "$0")/lib.sh"
setup piglit_wall
require_faker
start_xvfb
start_wall tiles 4
PIGLIT_EXPECTED=$it_src_dir/data/piglit-wall-expected.txt \
  piglit_like_direct wall env "LD_PRELOAD=$TESSERA_PRELOAD" CR_SPU_CHAIN=tilesort \
  "CR_SPU_OPTIONS=tilesort.servers=$SERVERS;tilesort.tiles=grid:2x2"
finish
