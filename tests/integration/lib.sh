# shellcheck shell=bash
# lib.sh: shared helpers of the integration tests; sourced, never run.
#
# Every test script starts the X server and programs it needs and stops all of them on exit
# (trap), so tests run in parallel (ctest -j) without sharing state. Paths come from the
# environment CTest sets (see CMakeLists.txt); defaults let a script also run by hand from
# the source tree with TESSERA_BUILD_DIR pointing at a build:
#   TESSERA_BUILD_DIR=build bash tests/integration/test_glxinfo.sh
#
#   TESSERA_BUILD_DIR  build tree (default: build next to the source tree)
#   TESSERA_FAKER      the faker library (default: $TESSERA_BUILD_DIR/lib/libcrfaker.so)
#   TESSERA_GL_DIR     directory with libGL.so.1 -> faker (default: $TESSERA_BUILD_DIR/lib/gl)
#   TESSERA_SPU_DIR    the SPUs the faker loads (default: $CR_SPU_DIR, else $TESSERA_BUILD_DIR/lib/spu)
#   TESSERA_TESTDRAW   tessera-testdraw (default: $TESSERA_BUILD_DIR/bin/tessera-testdraw)
#   TESSERA_IMGCMP     crimgcmp (default: $TESSERA_BUILD_DIR/bin/crimgcmp)
#   TESSERA_WORK_ROOT  where each test keeps its files (default: $TESSERA_BUILD_DIR/tests/work)
# Set here: TESSERA_PRELOAD, what LD_PRELOAD gets to run a program through the faker.
# Exit status: 0 pass, 1 fail, 77 skip (CTest SKIP_RETURN_CODE).

set -u

it_src_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
TESSERA_BUILD_DIR=$(cd "${TESSERA_BUILD_DIR:-$it_src_dir/../../build}" 2>/dev/null && pwd) || {
  echo "FAIL: build directory not found; set TESSERA_BUILD_DIR" >&2
  exit 1
}
TESSERA_FAKER=${TESSERA_FAKER:-$TESSERA_BUILD_DIR/lib/libcrfaker.so}
TESSERA_GL_DIR=${TESSERA_GL_DIR:-$TESSERA_BUILD_DIR/lib/gl}
TESSERA_SPU_DIR=${TESSERA_SPU_DIR:-${CR_SPU_DIR:-$TESSERA_BUILD_DIR/lib/spu}}
TESSERA_TESTDRAW=${TESSERA_TESTDRAW:-$TESSERA_BUILD_DIR/bin/tessera-testdraw}
TESSERA_IMGCMP=${TESSERA_IMGCMP:-$TESSERA_BUILD_DIR/bin/crimgcmp}
TESSERA_WORK_ROOT=${TESSERA_WORK_ROOT:-$TESSERA_BUILD_DIR/tests/work}

# A user's own faker settings must not leak into the direct runs, nor change the faked ones.
unset LD_PRELOAD CR_SPU_CHAIN CR_SPU_OPTIONS

# A sanitizer build (tools/setup/sanitize.sh): our binaries carry the sanitizer, the programs
# we run through the faker do not. ASan must be loaded before anything else of such a program
# (it refuses to start otherwise), so it goes first, then the faker: TESSERA_PRELOAD is what
# LD_PRELOAD gets (crlaunch does the same). Leaks are not looked for here (the programs and
# Mesa are not ours; the unit tests look for Tessera's).
TESSERA_SANITIZER_RT=$(ldd "$TESSERA_FAKER" 2>/dev/null |
  awk '$1 ~ /^lib(asan|tsan)\.so/ { print $3; exit }')
TESSERA_PRELOAD=$TESSERA_FAKER
if [ -n "$TESSERA_SANITIZER_RT" ]; then
  TESSERA_PRELOAD=$TESSERA_SANITIZER_RT:$TESSERA_FAKER
  export ASAN_OPTIONS="detect_leaks=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
fi

it_pids=()
it_failed=0

say() { echo "[$(date +%H:%M:%S)] $*"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
skip() {
  echo "SKIP: $*" >&2
  exit 77
}
# Records a failure but lets the test go on, so one run reports every difference it finds.
soft_fail() {
  echo "FAIL: $*" >&2
  it_failed=1
}
finish() {
  if [ "$it_failed" != 0 ]; then
    echo "FAILED (work files in $PWD)"
    exit 1
  fi
  echo "PASSED"
  exit 0
}

# Stops everything the test started: politely first, then for good. Runs on every exit.
it_cleanup() {
  local pid
  for pid in "${it_pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for pid in "${it_pids[@]}"; do
    for _ in $(seq 30); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  it_pids=()
}
trap it_cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# setup NAME: a fresh work directory for this test, made the current directory.
setup() {
  local dir=$TESSERA_WORK_ROOT/$1
  rm -rf "$dir"
  mkdir -p "$dir" || fail "cannot create $dir"
  cd "$dir" || fail "cannot enter $dir"
  say "test $1, work directory $dir"
}

require_cmd() {
  local c
  for c in "$@"; do
    command -v "$c" >/dev/null 2>&1 || skip "$c is not installed"
  done
}

require_file() {
  local f
  for f in "$@"; do
    [ -e "$f" ] || fail "$f does not exist (not built?)"
  done
}

# require_log FILE: a log the faker should have written; on failure the caller skips the
# checks that need it (soft failure, so the other results still show).
require_log() {
  [ -s "$1" ] && return 0
  soft_fail "$1 was not written (or is empty)"
  return 1
}

require_faker() {
  require_file "$TESSERA_FAKER"
}

# start_xvfb: starts a private Xvfb and exports DISPLAY. -displayfd makes the server pick a
# free display number itself (it takes the X lock files, so parallel tests never collide)
# and write it once it accepts connections, which also tells us when it is ready. -noreset
# matters: without it the server resets whenever its last client leaves, and clients that
# connect during the reset fail at random.
start_xvfb() {
  require_cmd Xvfb
  local fdfile=$PWD/xvfb.display prefix=()
  : >"$fdfile"
  # If this script is killed outright (a CTest timeout), the server dies with it.
  command -v setpriv >/dev/null 2>&1 && prefix=(setpriv --pdeathsig KILL)
  "${prefix[@]}" Xvfb -displayfd 3 -screen 0 1280x1024x24 +extension GLX -nolisten tcp \
    -noreset 3>"$fdfile" >"$PWD/xvfb.log" 2>&1 </dev/null &
  local pid=$!
  it_pids+=("$pid")
  local n=""
  for _ in $(seq 500); do
    n=$(head -n1 "$fdfile")
    [ -n "$n" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if [ -z "$n" ]; then
    cat "$PWD/xvfb.log" >&2
    fail "Xvfb did not start"
  fi
  export DISPLAY=:$n
  say "Xvfb on $DISPLAY (pid $pid)"
}

# faked CHAIN [OPTIONS]: sets the array FAKED to an env(1) prefix that runs a program through
# the faker with LD_PRELOAD:   faked print,passthrough "print.file=log"; "${FAKED[@]}" prog
# env goes after timeout(1) so that only the program under test loads the faker.
FAKED=()
faked() {
  # shellcheck disable=SC2034  # read by the test scripts that source this file
  FAKED=(env "LD_PRELOAD=$TESSERA_PRELOAD" "CR_SPU_CHAIN=$1" "CR_SPU_OPTIONS=${2:-}")
}

# check_faker_stderr FILE: the faker reports trouble on stderr as "tessera: ..."; anything
# that is not a warning is an error. Warnings are shown but do not fail the test.
check_faker_stderr() {
  local f=$1 errors
  if grep -i '^tessera:.*warn' "$f" >/dev/null; then
    echo "faker warnings in $f:"
    grep -i '^tessera:.*warn' "$f" | sort | uniq -c | head -20
  fi
  errors=$(grep '^tessera:' "$f" | grep -iv 'warn')
  if [ -n "$errors" ]; then
    soft_fail "faker errors in $f:"
    echo "$errors" | head -20 >&2
  fi
}

# check_exit RC EXPECTED WHAT: EXPECTED is "ok" (0) or "timeout" (124, killed by timeout).
check_exit() {
  local rc=$1 want=$2 what=$3
  case "$want" in
    ok) [ "$rc" = 0 ] && return 0 ;;
    timeout) [ "$rc" = 124 ] && return 0 ;;
  esac
  local why="exit status $rc"
  [ "$rc" = 124 ] && why="timed out"
  [ "$rc" = 137 ] && why="killed after not stopping on SIGTERM"
  [ "$rc" -gt 128 ] && [ "$rc" != 137 ] && why="killed by signal $((rc - 128)) ($(kill -l $((rc - 128)) 2>/dev/null))"
  soft_fail "$what: $why, expected $want"
  return 1
}

# expect_lines FILE ERE...: every pattern must match at least one line of FILE.
expect_lines() {
  local f=$1 p
  shift
  for p in "$@"; do
    grep -Eq -- "$p" "$f" || soft_fail "$f has no line matching /$p/"
  done
}

# show_tail FILE: the end of a log, for the CTest output when something went wrong.
show_tail() {
  echo "--- last lines of $1:"
  tail -n "${2:-15}" "$1" 2>/dev/null
  echo "---"
}

# same_image A B [crimgcmp args]: exact comparison unless args say otherwise.
# every_frame DIR FRAMES WHO: DIR has window 1's frames 0 to FRAMES-1, all that WHO drew
# (the render SPU's frame_dir of a server whose first window was WHO's).
every_frame() {
  local missing=0 k
  for ((k = 0; k < $2; k++)); do
    [ -e "$1/frame-w1-$(printf '%06d' "$k").png" ] || missing=$((missing + 1))
  done
  [ $missing = 0 ] || soft_fail "$missing of $3's $2 frames are missing on the server"
}

same_image() {
  local a=$1 b=$2 out rc
  shift 2
  out=$("$TESSERA_IMGCMP" "$a" "$b" --tol 0 --max-bad 0 "$@" 2>&1)
  rc=$?
  if [ $rc != 0 ]; then
    soft_fail "$a vs $b differ: $out"
    return 1
  fi
  return 0
}

# start_crserver NAME [CRSERVER ARGS...]: a crserver on a free loopback port with these
# arguments, logging to NAME.log, stopped with the test; sets ADDR to its address and
# SERVER_PID to its process. (start_server is the usual case: frames to NAME/.)
start_crserver() {
  local name=$1
  shift
  rm -f "$name.port"
  "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file "$name.port" "$@" >"$name.log" 2>&1 </dev/null &
  SERVER_PID=$!
  it_pids+=("$SERVER_PID")
  for _ in $(seq 500); do
    [ -s "$name.port" ] && break
    sleep 0.1
  done
  [ -s "$name.port" ] || { show_tail "$name.log"; fail "crserver $name did not start"; }
  ADDR=$(cat "$name.port")
}

# start_server NAME [OPTIONS]: a crserver on a free loopback port (the system picks it)
# writing frames to NAME/, with more SPU options if given (e.g. render.backend=egl), stopped
# with the test; sets ADDR to its address.
start_server() {
  mkdir -p "$1"
  start_crserver "$1" --options "render.frame_dir=$PWD/$1${2:+;$2}"
  say "crserver $1 on $ADDR"
}

# expect_frame DIR REFERENCE WHAT: waits up to 5 s for the first frame of window 1 in DIR/
# (servers write it after the program's swap) and compares it with REFERENCE exactly; a
# missing frame is a failure naming WHAT, with the end of DIR.log if a server wrote one.
expect_frame() {
  local dir=$1 ref=$2 what=$3 frame=$1/frame-w1-000000.png
  for _ in $(seq 250); do
    [ -e "$frame" ] && break
    sleep 0.1
  done
  if [ -e "$frame" ]; then
    same_image "$ref" "$frame" --diff "diff-$dir.png"
  else
    soft_fail "$what: no frame was written ($frame)"
    [ -e "$dir.log" ] && show_tail "$dir.log"
  fi
}

# start_wall NAME N [OPTIONS]: N crservers on free loopback ports, all writing their tiles'
# frames to NAME/ (tile frames are named by tile: frame-tile<T>-NNNNNN.png), with more SPU
# options if given; sets SERVERS to their addresses, comma-separated, in order.
start_wall() {
  local name=$1 n=$2 extra=${3:+;$3} i
  mkdir -p "$name"
  SERVERS=""
  for ((i = 0; i < n; i++)); do
    "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file "$name.s$i.port" \
      --options "render.frame_dir=$PWD/$name$extra" >"$name.s$i.log" 2>&1 </dev/null &
    it_pids+=("$!")
  done
  for ((i = 0; i < n; i++)); do
    for _ in $(seq 500); do
      [ -s "$name.s$i.port" ] && break
      sleep 0.1
    done
    [ -s "$name.s$i.port" ] || { show_tail "$name.s$i.log"; fail "crserver $i of $name did not start"; }
    SERVERS+="${SERVERS:+,}$(cat "$name.s$i.port")"
  done
  say "wall $name: $n servers"
}

# wait_tiles DIR COUNT FRAME: waits up to 5 s until DIR/ holds frame FRAME of tiles
# 0..COUNT-1.
wait_tiles() {
  local dir=$1 count=$2 frame t ok
  frame=$(printf '%06d' "$3")
  for _ in $(seq 250); do
    ok=1
    for ((t = 0; t < count; t++)); do [ -e "$dir/frame-tile$t-$frame.png" ] || ok=0; done
    [ $ok = 1 ] && return 0
    sleep 0.1
  done
  return 1
}

# piglit_like_direct NAME WRAP...: runs the public piglit list (data/piglit-gl12-public.txt,
# or PIGLIT_LIST) in both modes, -fbo and window (which reads back with glReadPixels and never
# swaps; PIGLIT_MODES picks), directly and with WRAP in front of every test; every test that
# passes directly must pass through WRAP, and at least PIGLIT_MIN_PASS (40) pass directly.
# Results are in NAME-{direct,through}-{fbo,window}.tsv.
piglit_like_direct() {
  local name=$1 mode nofbo bad total list=${PIGLIT_LIST:-$it_src_dir/data/piglit-gl12-public.txt}
  shift
  require_file /usr/lib/x86_64-linux-gnu/piglit/bin/shader_runner
  # TMO only catches a hang: a test is never judged by its speed. 30 s was hit once on a
  # fresh machine under full load (gl-1.0-blend-func -fbo through the wall, 25 s directly).
  for mode in ${PIGLIT_MODES:-fbo window}; do
    nofbo=0
    [ $mode = window ] && nofbo=1
    NOFBO=$nofbo TMO=300 LOGDIR=$PWD/$name-direct-$mode.logs GLWRAP="" \
      bash "$it_src_dir/run-piglit-list.sh" "$list" >"$name-direct-$mode.tsv" 2>&1
    NOFBO=$nofbo TMO=300 LOGDIR=$PWD/$name-through-$mode.logs GLWRAP="$*" \
      bash "$it_src_dir/run-piglit-list.sh" "$list" >"$name-through-$mode.tsv" 2>&1
    say "piglit $mode direct: $(tail -n 1 "$name-direct-$mode.tsv")"
    say "piglit $mode through $name: $(tail -n 1 "$name-through-$mode.tsv")"
    total=$(grep -c '^pass' "$name-direct-$mode.tsv")
    [ "$total" -ge "${PIGLIT_MIN_PASS:-40}" ] || soft_fail "piglit $mode: only $total tests pass directly"
    # PIGLIT_EXPECTED: a list of tests known to fail this way, each with its reason (the
    # commands as in the list, compared without -fbo).
    local expected=/dev/null
    [ -n "${PIGLIT_EXPECTED:-}" ] && expected=$PIGLIT_EXPECTED
    bad=$(awk -F'\t' 'function key(c) { sub(/ -fbo$/, "", c); gsub(/ -fbo /, " ", c); return c }
                      FILENAME == ARGV[1] { if ($0 !~ /^#/ && $0 != "") { c = $0; sub(/ *#.*/, "", c); known[key(c)] = 1 }; next }
                      FILENAME == ARGV[2] { if ($1 == "pass") want[$3] = 1; next }
                      ($3 in want) && $1 != "pass" && !(key($3) in known) { print $1 "\t" $3 }
                      ($3 in want) && $1 == "pass" && (key($3) in known) { print "unexpected pass\t" $3 }' \
      "$expected" "$name-direct-$mode.tsv" "$name-through-$mode.tsv")
    if [ -n "$bad" ]; then
      soft_fail "piglit $mode: these pass directly but not through $name (or pass where $expected says they fail):"
      echo "$bad"
    fi
  done
}

# glmark2_like_direct NAME WRAP...: glmark2 --validate in a window and off-screen, directly
# and with WRAP in front; every scene's validation result must be the direct one's. Logs are
# glmark2-direct-MODE.log and glmark2-NAME-MODE.log.
# GLMARK2 names the program (default glmark2; glmark2-es2 is its OpenGL ES 2 build on EGL).
glmark2_like_direct() {
  local name=$1 mode d w gm=${GLMARK2:-glmark2}
  shift
  for mode in window off-screen; do
    local arg=()
    [ $mode = off-screen ] && arg=(--off-screen)
    timeout -k 5 600 "$gm" --validate "${arg[@]}" >"glmark2-direct-$mode.log" 2>&1
    check_exit $? ok "$gm $mode direct" || show_tail "glmark2-direct-$mode.log"
    timeout -k 5 1200 "$@" "$gm" --validate "${arg[@]}" >"glmark2-$name-$mode.log" 2>&1
    check_exit $? ok "$gm $mode through $name" || show_tail "glmark2-$name-$mode.log"
    d=$(grep -o '^.*Validation: [A-Za-z]*' "glmark2-direct-$mode.log")
    w=$(grep -o '^.*Validation: [A-Za-z]*' "glmark2-$name-$mode.log")
    [ -n "$d" ] || soft_fail "glmark2 $mode direct validated nothing"
    if [ "$d" != "$w" ]; then
      soft_fail "glmark2 $mode: the validation through $name differs from direct:"
      diff <(echo "$d") <(echo "$w")
    else
      say "glmark2 $mode: $(echo "$d" | grep -c Success) scenes validated through $name, as directly"
    fi
  done
}

# no_leftovers WHAT: no process has this test's work directory in its command line.
no_leftovers() {
  local left
  left=$(pgrep -af -- "$PWD/" | grep -v "^$$ ")
  if [ -n "$left" ]; then
    soft_fail "$1: processes left behind:"
    echo "$left" >&2
    pkill -KILL -f -- "$PWD/"
  fi
}
