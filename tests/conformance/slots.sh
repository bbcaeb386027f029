# shellcheck shell=bash
# slots.sh: servers for piglit runs through Tessera, one set per concurrent test; sourced
# after tests/integration/lib.sh (whose it_pids and cleanup stop them), never run.
#
# piglit starts its tests itself, with no per-test wrapper, and runs several at once; two
# tests against the same servers would draw into the same windows. So each concurrent slot
# gets servers of its own and a file DIR/slot-K with the options that reach them, and every
# test process, through CR_SERVER_SLOTS=DIR, takes a free slot for its lifetime
# (docs/spus.md, "Server slots").

CONFORM_DIR=${CONFORM_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)}
CONFORM_PIGLIT=${CONFORM_PIGLIT:-/usr/lib/x86_64-linux-gnu/piglit}
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
SLOT_PIDS=()

# slot_server NAME SLOTFILE: a crserver on a free loopback port, writing no frames, logging
# to NAME.log, serving the slot described in SLOTFILE. CONFORM_SERVER_OPTIONS, when set, is
# the servers' --options (e.g. render.backend=egl).
slot_server() {
  local options=()
  [ -z "${CONFORM_SERVER_OPTIONS:-}" ] || options=(--options "$CONFORM_SERVER_OPTIONS")
  "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file "$1.port" "${options[@]}" \
    >"$1.log" 2>&1 </dev/null &
  it_pids+=("$!")
  SLOT_PIDS+=("$!|$1|$2")
}

# wait_port NAME: sets PORT to the address NAME's server wrote once it accepted clients.
# Not for $(...): its failure must end the script, not a subshell.
wait_port() {
  for _ in $(seq 300); do
    [ -s "$1.port" ] && break
    sleep 0.1
  done
  [ -s "$1.port" ] || { show_tail "$1.log"; fail "crserver $1 did not start"; }
  PORT=$(cat "$1.port")
}

# start_slots MODE COUNT DIR: COUNT slots of MODE (one: a server each; wall: four, a 2x2
# grid of whatever window the test opens) described in DIR/slot-K. Sets SLOT_CHAIN to the
# chain the tests run.
start_slots() {
  local mode=$1 count=$2 dir=$3 k i
  rm -rf "$dir"
  mkdir -p "$dir"
  SLOT_PIDS=()
  SLOT_DEATHS=$PWD/$mode-server-deaths.txt
  rm -f "$SLOT_DEATHS"
  for ((k = 0; k < count; k++)); do
    case $mode in
      one) slot_server "$dir/s$k" "$dir/slot-$k" ;;
      wall) for ((i = 0; i < 4; i++)); do slot_server "$dir/s$k-$i" "$dir/slot-$k"; done ;;
      *) fail "start_slots: unknown mode $mode" ;;
    esac
  done
  for ((k = 0; k < count; k++)); do
    case $mode in
      one)
        wait_port "$dir/s$k"
        echo "pack.server=$PORT" >"$dir/slot-$k.tmp"
        ;;
      wall)
        local servers=""
        for ((i = 0; i < 4; i++)); do
          wait_port "$dir/s$k-$i"
          servers+="${servers:+,}$PORT"
        done
        printf 'tilesort.servers=%s\ntilesort.tiles=grid:2x2\n' "$servers" >"$dir/slot-$k.tmp"
        ;;
    esac
    mv "$dir/slot-$k.tmp" "$dir/slot-$k"
  done
  # shellcheck disable=SC2034  # read by the scripts that source this file
  case $mode in
    one) SLOT_CHAIN=pack ;;
    wall) SLOT_CHAIN=tilesort ;;
  esac
  say "$mode: $count slots in $dir ($(tr '\n' ' ' <"$dir/slot-0"))"
}

# watch_slots: a server that died (a client's stream crashed it) is written down in
# SLOT_DEATHS with the command line of the test that held its slot, and started again on
# its address once that test has ended (holding the slot's lock meanwhile, so no other test
# meets the dead server). Called by piglit_run while piglit runs.
watch_slots() {
  local i e pid name file inode holder lockfd addr state
  for i in "${!SLOT_PIDS[@]}"; do
    e=${SLOT_PIDS[$i]}
    pid=${e%%|*} name=${e#*|} file=${e##*|}
    name=${name%|*}
    # A dead child stays a zombie (state Z) until it is waited for.
    state=""
    read -r _ _ state _ <"/proc/$pid/stat" 2>/dev/null
    [ -n "$state" ] && [ "$state" != Z ] && continue
    wait "$pid" 2>/dev/null
    inode=$(stat -c %i "$file")
    holder=$(awk -v ino="$inode" '$2 == "FLOCK" { split($6, f, ":"); if (f[3] == ino) { print $5; exit } }' /proc/locks)
    holder=${holder:+$(tr '\0' ' ' <"/proc/$holder/cmdline" 2>/dev/null)}
    {
      echo "$(date +%H:%M:%S) crserver $name of $(basename "$file") died; the test holding the slot: ${holder:-(already gone)}"
      grep -v 'OSMesa has no GL' "$name.log" | tail -n 5 | sed 's/^/    /'
    } >>"$SLOT_DEATHS"
    say "crserver $name died (see $SLOT_DEATHS); starting it again"
    addr=$(cat "$name.port")
    exec {lockfd}<"$file"
    flock -x "$lockfd"
    rm -f "$name.port"
    "$TESSERA_CRSERVER" --listen "$addr" --port-file "$name.port" >>"$name.log" 2>&1 \
      </dev/null {lockfd}<&- &
    it_pids+=("$!")
    SLOT_PIDS[i]="$!|$name|$file"
    wait_port "$name"
    exec {lockfd}<&-
  done
}

# check_slots WHAT: no server died during the run (SLOT_DEATHS says which and why).
check_slots() {
  if [ -s "$SLOT_DEATHS" ]; then
    soft_fail "$1: servers died during the run:"
    cat "$SLOT_DEATHS" >&2
    return 1
  fi
  return 0
}

# stop_slots: stops the current slots' servers (the cleanup would, at exit; this frees them
# before the next mode's).
stop_slots() {
  local e pid
  for e in "${SLOT_PIDS[@]}"; do kill -TERM "${e%%|*}" 2>/dev/null; done
  for e in "${SLOT_PIDS[@]}"; do
    pid=${e%%|*}
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  SLOT_PIDS=()
}

# piglit_run NAME TESTS JOBS TIMEOUT [ENV...]: piglit's `quick` profile restricted to the
# tests listed in TESTS, results in NAME/, ENV (VAR=value) in front of the runner and so of
# every test. Prints a progress line while it runs. piglit runs its tests that may not run
# concurrently in a second pool beside the JOBS concurrent ones: JOBS + 1 run at once.
piglit_run() {
  local name=$1 tests=$2 jobs=$3 timeout=$4 total pid rc start
  shift 4
  total=$(grep -c . "$tests")
  rm -rf "$name"
  start=$(date +%s)
  # PIGLIT_NO_FAST_SKIP: without wflinfo (Debian ships none) piglit would take the GL and
  # GLSL versions for 0.0 and skip every test that needs one, without running it.
  # PIGLIT_RUN_PLATFORM: piglit's platform, glx unless a caller says (the egl suite's tests
  # run on x11_egl only).
  env PIGLIT_NO_FAST_SKIP=1 "$@" piglit run quick --test-list "$tests" -p "${PIGLIT_RUN_PLATFORM:-glx}" -j "$jobs" --timeout "$timeout" \
    -l dummy "$PWD/$name" >"$name.log" 2>&1 </dev/null &
  pid=$!
  it_pids+=("$pid")
  # A line every 10 s on a terminal (rewritten in place), every minute into a log; the
  # servers are looked at every second.
  local every=60 n=0
  [ -t 1 ] && every=10
  progress_line "$name" "$total" "$start"
  while kill -0 "$pid" 2>/dev/null; do
    watch_slots
    sleep 1
    n=$((n + 1))
    [ $((n % every)) = 0 ] && progress_line "$name" "$total" "$start"
  done
  wait "$pid"
  rc=$?
  progress_line "$name" "$total" "$start"
  [ -t 1 ] && echo
  if [ $rc != 0 ] || ! ls "$name"/results.json* >/dev/null 2>&1; then
    show_tail "$name.log" 30
    soft_fail "piglit run $name: exit status $rc, no results"
    return 1
  fi
  say "$name: $(($(date +%s) - start)) s"
  # Tests that started in the moment between a server's death and its restart found no
  # server: that says nothing about them, so they run once more (NAME-rerun, whose results
  # conform.py takes over NAME's).
  if [[ $name != *-rerun && " $* " == *" CR_SERVER_SLOTS="* ]]; then
    /usr/bin/python3 "$CONFORM_DIR/conform.py" lost "$name" >"$name-lost.txt"
    if [ -s "$name-lost.txt" ]; then
      say "$name: $(grep -c . "$name-lost.txt") tests found no server; running them again"
      piglit_run "$name-rerun" "$name-lost.txt" "$jobs" "$timeout" "$@"
    fi
  fi
}

progress_line() {
  local line
  line="[$(date +%H:%M:%S)] $1: $(/usr/bin/python3 "$CONFORM_DIR/conform.py" progress "$1" "$2"), $(($(date +%s) - $3)) s"
  if [ -t 1 ]; then printf '\r%s ' "$line"; else echo "$line"; fi
}
