#!/bin/bash
# An unknown SPU in CR_SPU_CHAIN must stop the program with a message that names it and the
# SPUs there are, not crash, hang or run without the chain asked for.
source "$(dirname "$0")/lib.sh"
setup bad_spu
require_file "$TESSERA_TESTDRAW"
require_faker
start_xvfb

# The SPUs the message should offer: what the SPU directory holds (lib<name>spu.so).
spus=()
for f in "$TESSERA_SPU_DIR"/lib*spu.so; do
  [ -e "$f" ] || continue
  f=${f##*/lib}
  spus+=("${f%spu.so}")
done
[ "${#spus[@]}" -gt 0 ] || spus=(passthrough)
echo "SPUs in $TESSERA_SPU_DIR: ${spus[*]}"

chains=(nosuchspu)
# With a known SPU first, the loader has to get past it to find the bad one.
[[ " ${spus[*]} " == *" print "* ]] && chains+=("print,nosuchspu")
for chain in "${chains[@]}"; do
  name=${chain//,/-}
  faked "$chain"
  timeout -k 5 100 "${FAKED[@]}" "$TESSERA_TESTDRAW" --out "$name.png" >"$name.out" 2>"$name.err"
  rc=$?
  echo "CR_SPU_CHAIN=$chain: exit status $rc; stderr:"
  sed 's/^/  /' "$name.err" | head -20
  if [ $rc = 0 ]; then
    soft_fail "CR_SPU_CHAIN=$chain: the program succeeded"
  elif [ $rc = 124 ] || [ $rc = 137 ]; then
    soft_fail "CR_SPU_CHAIN=$chain: the program hung"
  elif [ $rc -gt 128 ] && [ $rc != 134 ]; then
    # abort() is an acceptable way to refuse; a segfault is not.
    soft_fail "CR_SPU_CHAIN=$chain: killed by signal $((rc - 128)) ($(kill -l $((rc - 128))))"
  fi
  grep '^tessera:' "$name.err" | grep -q nosuchspu ||
    soft_fail "CR_SPU_CHAIN=$chain: no 'tessera:' message naming nosuchspu"
  for spu in "${spus[@]}"; do
    grep '^tessera:' "$name.err" | grep -qw "$spu" ||
      soft_fail "CR_SPU_CHAIN=$chain: the message does not list the SPU '$spu'"
  done
done
finish
