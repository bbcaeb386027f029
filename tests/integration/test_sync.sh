#!/bin/bash
# GL_CR_synchronization on one crserver with several clients (tessera-ranks, one process per
# rank through pack): the order in which the server executed the ranks' marker calls, as its
# print SPU logged them, shows that
#  - barrier: no rank's marker after round k's barrier comes before any rank's marker before
#    it (3 ranks, 3 rounds; the last rank starts late), and the server's perf counts the time
#    streams waited (time_ns.barrier);
#  - semaphore: the two ranks parked on a semaphore go on only after the V's, in the order
#    they started waiting;
#  - compose: blended quads drawn by 2 and 3 ranks in barrier order, into the one window all
#    ranks share, make the frame 1 rank draws, swapped once;
#  - deadlock: 2 ranks at a barrier of 3 are reported with the barrier they wait on, their
#    streams are dropped once their programs have gone, and the server serves on.
source "$(dirname "$0")/lib.sh"
setup sync
RANKS=${TESSERA_RANKS:-$(dirname "$TESSERA_TESTDRAW")/tessera-ranks}
require_file "$RANKS" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER"
require_faker
start_xvfb

# serve NAME [crserver flags]: a crserver whose perf SPU writes NAME.perf.jsonl, whose print
# SPU logs the markers to NAME.calls and
# whose render SPU (egl: its windows' pixels are shared by every client's context) writes
# frames to NAME/; sets ADDR and SERVER_PID.
serve() {
  local name=$1
  shift
  mkdir -p "$name"
  start_crserver "$name" --chain perf,print,render \
    --options "perf.file=$PWD/$name.perf.jsonl;print.file=$PWD/$name.calls;print.filter=glClearStencil;render.backend=egl;render.frame_dir=$PWD/$name" \
    "$@"
}

# ranks NAME N SCENARIO: N ranks of tessera-ranks at once against ADDR; false if one failed.
ranks() {
  local name=$1 n=$2 scenario=$3 r pids=() ok=0
  faked pack "pack.server=$ADDR"
  for ((r = 0; r < n; r++)); do
    CR_RANK=$r CR_SIZE=$n timeout -k 5 200 "${FAKED[@]}" "$RANKS" --scenario "$scenario" \
      >"$name.r$r.out" 2>"$name.r$r.err" &
    pids+=("$!")
  done
  for r in "${!pids[@]}"; do
    wait "${pids[$r]}"
    check_exit $? ok "$name: rank $r" || { show_tail "$name.r$r.err"; ok=1; }
  done
  return $ok
}

# stop_server: SIGTERM, and wait; the print SPU's file is complete then.
stop_server() {
  kill -TERM "$SERVER_PID"
  for _ in $(seq 500); do
    kill -0 "$SERVER_PID" 2>/dev/null || return 0
    sleep 0.1
  done
  soft_fail "crserver did not stop on SIGTERM"
}

markers() { grep -o 'glClearStencil([0-9]*)' "$1" | tr -dc '0-9\n'; }

# Barriers.
serve barrier
ranks barrier 3 barrier
stop_server
markers barrier.calls >barrier.order
python3 - barrier.order <<'PY' || soft_fail "barrier: the server ran a marker past a barrier too early (barrier.order)"
import sys
order = [int(l) for l in open(sys.argv[1]) if l.strip()]
pos = {m: i for i, m in enumerate(order)}
want = [r * 1000 + s for r in range(3) for s in (10, 11, 12, 20, 21, 22)]
missing = [m for m in want if m not in pos]
if missing or len(order) != len(want):
    sys.exit("markers: got %s, missing %s" % (order, missing))
for k in range(3):
    before = max(pos[r * 1000 + 10 + k] for r in range(3))
    after = min(pos[r * 1000 + 20 + k] for r in range(3))
    if before > after:
        sys.exit("round %d: %s" % (k, order))
print("barrier order ok: %s" % order)
PY
# In every round two of the three streams wait for the last: the server's perf says how long.
grep -q '"trigger":"exit".*"time_ns.barrier":[1-9]' barrier.perf.jsonl ||
  soft_fail "barrier: the server's perf has no time_ns.barrier in its exit row"

# Semaphores.
serve semaphore
ranks semaphore 3 semaphore
stop_server
order=$(markers semaphore.calls | tr '\n' ' ')
[ "$order" = "1030 2030 50 1040 2040 " ] ||
  soft_fail "semaphore: the server ran the markers in the order '$order', expected '1030 2030 50 1040 2040 '"
say "semaphore order: $order"

# One window, every rank's drawing, one swap.
for n in 1 2 3; do
  serve "compose$n"
  ranks "compose$n" "$n" compose
  stop_server
  [ -e "compose$n/frame-w1-000000.png" ] || soft_fail "compose$n: no frame"
  [ -e "compose$n/frame-w1-000001.png" ] && soft_fail "compose$n: the ranks' swaps were not combined into one"
done
for n in 2 3; do
  same_image compose1/frame-w1-000000.png "compose$n/frame-w1-000000.png" --diff "diff-compose$n.png"
done
if grep -q 'a second context draws into a window of the osmesa backend' compose3.log; then
  soft_fail "compose3: the egl backend was not used"
fi

# A deadlock: reported after --deadlock-timeout, with the clients and the barrier.
serve deadlock --deadlock-timeout 1
ranks deadlock 2 deadlock
for _ in $(seq 500); do
  grep -q 'dropping the waiting streams' deadlock.log && break
  sleep 0.1
done
grep -q "deadlock: every client's stream waits" deadlock.log ||
  soft_fail "deadlock: no deadlock report in deadlock.log"
n=$(grep -c "client [12] .*waits at barrier 3 (2 of 3 arrived)" deadlock.log)
[ "$n" = 2 ] || soft_fail "deadlock: the report names $n of the 2 clients waiting at barrier 3"
grep -q 'dropping the waiting streams of the 2 client(s)' deadlock.log ||
  soft_fail "deadlock: the gone clients' streams were not dropped"
# The server goes on.
ranks deadlock-after 1 barrier || soft_fail "deadlock: the server did not serve a client afterwards"
stop_server
[ -e deadlock/frame-w1-000000.png ] || soft_fail "deadlock: the later client's frame is missing"
show_tail deadlock.log
finish
