#!/bin/bash
# The faker's configuration from the environment: CR_SPU_DIR and CR_SYSTEM_GL_PATH are
# honoured, and mistakes in them or in CR_SPU_OPTIONS stop the program with a "tessera:"
# message that says what is wrong, rather than a crash or a silently different chain.
source "$(dirname "$0")/lib.sh"
setup config
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_SPU_DIR/libpassthroughspu.so"
require_faker
start_xvfb

system_gl=${TESSERA_SYSTEM_GL:-}
[ -n "$system_gl" ] || system_gl=$(ldconfig -p | awk '/libGL\.so\.1 .*x86-64/ {print $NF; exit}')
[ -e "$system_gl" ] || fail "cannot find the system libGL.so.1 (set TESSERA_SYSTEM_GL)"

timeout -k 5 100 "$TESSERA_TESTDRAW" --out direct.png >direct.out 2>&1
check_exit $? ok "tessera-testdraw direct" || show_tail direct.out

# works NAME ENV...: the run succeeds without faker errors and draws the direct picture.
works() {
  local name=$1
  shift
  timeout -k 5 100 env LD_PRELOAD="$TESSERA_PRELOAD" "$@" "$TESSERA_TESTDRAW" --out "$name.png" \
    >"$name.out" 2>"$name.err"
  check_exit $? ok "$name ($*)" || { show_tail "$name.err"; return; }
  check_faker_stderr "$name.err"
  same_image direct.png "$name.png" --diff "diff-$name.png"
}

# refused NAME WORD... -- ENV...: the run fails (not by a crash or a hang) and a "tessera:"
# line on stderr contains every WORD.
refused() {
  local name=$1 words=() rc w
  shift
  while [ "$1" != -- ]; do
    words+=("$1")
    shift
  done
  shift
  timeout -k 5 100 env LD_PRELOAD="$TESSERA_PRELOAD" "$@" "$TESSERA_TESTDRAW" --out "$name.png" \
    >"$name.out" 2>"$name.err"
  rc=$?
  echo "$name ($*): exit status $rc: $(grep '^tessera:' "$name.err" | head -3)"
  if [ $rc = 0 ]; then
    soft_fail "$name: the program ran although the configuration is wrong"
  elif [ $rc = 124 ] || [ $rc = 137 ]; then
    soft_fail "$name: the program hung"
  elif [ $rc -gt 128 ] && [ $rc != 134 ]; then
    soft_fail "$name: killed by signal $((rc - 128)) ($(kill -l $((rc - 128))))"
  fi
  for w in "${words[@]}"; do
    grep '^tessera:' "$name.err" | grep -qF -- "$w" ||
      soft_fail "$name: no 'tessera:' message containing '$w'"
  done
}

# An SPU directory holding only passthrough.
mkdir spu
ln -s "$TESSERA_SPU_DIR/libpassthroughspu.so" spu/
works spu-dir CR_SPU_DIR="$PWD/spu" CR_SPU_CHAIN=passthrough
refused spu-dir-missing print "$PWD/spu" passthrough -- CR_SPU_DIR="$PWD/spu" \
  CR_SPU_CHAIN=print,passthrough
refused spu-dir-empty "$PWD/nospus" -- CR_SPU_DIR="$PWD/nospus" CR_SPU_CHAIN=passthrough

works system-gl CR_SYSTEM_GL_PATH="$system_gl" CR_SPU_CHAIN=passthrough
refused system-gl-missing /nonexistent/libGL.so.1 -- CR_SYSTEM_GL_PATH=/nonexistent/libGL.so.1 \
  CR_SPU_CHAIN=passthrough

refused bad-option bogus -- CR_SPU_CHAIN=print,passthrough "CR_SPU_OPTIONS=print.bogus=1"
refused option-for-absent-spu print -- CR_SPU_CHAIN=passthrough "CR_SPU_OPTIONS=print.file=x.log"
refused print-file-unwritable /nonexistent/x.log -- CR_SPU_CHAIN=print,passthrough \
  "CR_SPU_OPTIONS=print.file=/nonexistent/x.log"
refused empty-chain CR_SPU_CHAIN -- CR_SPU_CHAIN=
finish
