#!/bin/bash
# Whatever ends a crlaunch run, it leaves no process behind:
#  - a program that crashes (SIGSEGV), leaving a background child of its own;
#  - SIGINT to crlaunch while the program draws (it is passed on to the program);
#  - the server killed while the program draws (crlaunch stops the program, exits non-zero).
# The marker for "its processes" is this test's work directory, which every command line
# of the run contains (crserver's --out, the program's arguments).
source "$(dirname "$0")/lib.sh"
setup launch_cleanup
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
TESSERA_CRSERVER=${TESSERA_CRSERVER:-$TESSERA_BUILD_DIR/bin/crserver}
conf=$(cd "$it_src_dir/../../conf" && pwd)
require_file "$TESSERA_CRLAUNCH" "$TESSERA_CRSERVER" "$TESSERA_TESTDRAW" "$conf/one-server.toml"
require_faker
start_xvfb

# leftovers NAME: the processes of run NAME still alive (its out directory is $PWD/NAME).
leftovers() { pgrep -af -- "$PWD/$1" | grep -v "^$$ "; }
no_leftovers() {
  local left
  left=$(leftovers "$1")
  if [ -n "$left" ]; then
    soft_fail "$1: processes left behind:"
    echo "$left" >&2
    pkill -KILL -f -- "$PWD/$1"
  fi
}

# start_bg NAME ARGS...: crlaunch in the background (with job control, so SIGINT is not
# ignored in it, as it would be in a script's background job); sets PID.
start_bg() {
  local name=$1
  shift
  set -m
  "$TESSERA_CRLAUNCH" "$@" >"$name.out" 2>"$name.err" </dev/null &
  PID=$!
  set +m
  it_pids+=("$PID")
}

# wait_for FILE WHAT: up to 20 s.
wait_for() {
  for _ in $(seq 1000); do
    [ -e "$1" ] && return 0
    sleep 0.1
  done
  soft_fail "$2: $1 did not appear"
  return 1
}

# wait_exit PID: waits up to 30 s for it to end; sets RC (124 if it did not end).
wait_exit() {
  for _ in $(seq 1500); do
    kill -0 "$1" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$1" 2>/dev/null; then
    kill -KILL "$1"
    wait "$1"
    RC=124
    return
  fi
  wait "$1"
  RC=$?
}

# Under ASan (a sanitizer build preloads its runtime into the program) a SIGSEGV is ASan's
# report and exit status 1; these crashes are the test's own kill, which must stay a signal.
crash_env=(env "ASAN_OPTIONS=handle_segv=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}")
say "a program that crashes, leaving a child behind"
printf 'while :; do sleep 1; done\n' >"$PWD/crash-child.sh"
mkdir crash
timeout -k 5 300 "${crash_env[@]}" "$TESSERA_CRLAUNCH" "$conf/one-server.toml" --out "$PWD/crash" -- \
  sh -c "sh $PWD/crash/../crash-child.sh & kill -SEGV \$\$" >crash.out 2>crash.err
rc=$?
[ $rc = 139 ] || { soft_fail "crashed program: crlaunch returned $rc, expected 139"; show_tail crash.err; }
grep -q "the program ended: killed by signal 11" crash.err || soft_fail "no message about the crash"
no_leftovers crash

say "a GL program that crashes while it draws"
timeout -k 5 300 "${crash_env[@]}" "$TESSERA_CRLAUNCH" "$conf/one-server.toml" --out "$PWD/crash-gl" -- \
  sh -c "$TESSERA_TESTDRAW --scene basic --size 64x64 --frames 100000 --out $PWD/crash-gl/x.png & \
         p=\$!; while [ ! -e $PWD/crash-gl/frames/frame-w1-000003.png ]; do sleep 0.1; done; \
         kill -SEGV \$p; wait \$p" >crash-gl.out 2>crash-gl.err
rc=$?
[ $rc = 139 ] || { soft_fail "crashed GL program: crlaunch returned $rc, expected 139"; show_tail crash-gl.err; }
no_leftovers crash-gl

say "SIGINT to crlaunch while the program draws"
start_bg int "$conf/one-server.toml" --out "$PWD/int" -- "$TESSERA_TESTDRAW" --scene basic \
  --size 64x64 --frames 100000 --out "$PWD/int/x.png"
if wait_for int/frames/frame-w1-000003.png "SIGINT run"; then
  leftovers int | grep -q crserver || soft_fail "SIGINT run: no crserver was running"
  leftovers int | grep -q tessera-testdraw || soft_fail "SIGINT run: the program was not running"
  kill -INT "$PID"
  wait_exit "$PID"
  # tessera-testdraw does not catch SIGINT: it ends by it, and crlaunch says so.
  [ "$RC" = 130 ] || { soft_fail "SIGINT: crlaunch returned $RC, expected 130"; show_tail int.err; }
  grep -q "got Interrupt; passing it to the program" int.err || soft_fail "SIGINT: no message"
fi
no_leftovers int

say "the server killed while the program draws"
start_bg kill "$conf/one-server.toml" --out "$PWD/kill" -- "$TESSERA_TESTDRAW" --scene basic \
  --size 64x64 --frames 100000 --out "$PWD/kill/x.png"
if wait_for kill/frames/frame-w1-000003.png "server-kill run"; then
  server=$(pgrep -f -- "crserver --config .* --out $PWD/kill")
  [ -n "$server" ] || soft_fail "server-kill run: no crserver found"
  [ -n "$server" ] && kill -KILL $server
  wait_exit "$PID"
  [ "$RC" != 0 ] && [ "$RC" != 124 ] ||
    { soft_fail "server killed: crlaunch returned $RC, expected a failure"; show_tail kill.err; }
  grep -q "server 'server0' ended during the run (killed by signal 9" kill.err ||
    soft_fail "server killed: crlaunch did not say so"
  say "crlaunch returned $RC after the server was killed"
fi
no_leftovers kill
finish
