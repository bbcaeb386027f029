#!/bin/bash
# A fixed slice of the conformance run (tests/conformance/slice.txt, about 200 piglit tests
# across all its suites) directly, through one crserver and through a 2x2 wall: every test
# that passes directly passes through both, except the known bugs the slice file marks
# (`#known one,wall: reason`), which must still fail (a fixed one fails the test until its
# mark is removed). The full run: tests/conformance/run.sh.
source "$(dirname "$0")/lib.sh"
CONFORM_DIR=$it_src_dir/../conformance
source "$CONFORM_DIR/slots.sh"
setup conformance_slice
require_faker
require_cmd piglit
require_file "$TESSERA_CRSERVER" "$CONFORM_PIGLIT/bin/shader_runner"
start_xvfb
slice=$CONFORM_DIR/slice.txt
sed 's/[[:space:]]*#.*//' "$slice" | grep . >tests.txt
say "$(grep -c . tests.txt) tests of $slice"
# One concurrent job (two tests at once, with piglit's serial pool) and a timeout no loaded
# machine reaches: nothing here is judged by speed.
piglit_run direct tests.txt 1 300
for mode in one wall; do
  start_slots $mode 2 slots-$mode
  piglit_run $mode tests.txt 1 300 "LD_PRELOAD=$TESSERA_PRELOAD" "CR_SPU_DIR=$TESSERA_SPU_DIR" \
    "CR_SPU_CHAIN=$SLOT_CHAIN" "CR_SERVER_SLOTS=$PWD/slots-$mode"
  check_slots $mode
  stop_slots
  /usr/bin/python3 "$CONFORM_DIR/conform.py" slice-check --tests "$slice" --direct direct \
    --through $mode --mode $mode || soft_fail "the slice through $mode (see above)"
done
finish
