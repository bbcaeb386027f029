#!/bin/bash
# Barriers of several ranks through tilesort, on a wall where server 0 shows two tiles of
# every rank (so each rank reaches every barrier twice there, once per tile connection).
# tessera-ranks --scenario barrier (3 ranks, 3 rounds of marker(10+k), glBarrierExecCR,
# marker(20+k); the last rank starts late) runs through tilesort; each server's print SPU
# logs the markers it ran, in order. On every server no marker after round k's barrier may
# come before a marker before it, and every stream's markers are there: on server 0 that
# holds only if tilesort created the barrier there for 3 ranks times 2 streams.
source "$(dirname "$0")/lib.sh"
setup wall_barrier
RANKS=${TESSERA_RANKS:-$(dirname "$TESSERA_TESTDRAW")/tessera-ranks}
require_file "$RANKS" "$TESSERA_CRSERVER"
require_faker
require_cmd python3
start_xvfb

SERVERS=""
for i in 0 1 2; do
  mkdir -p "frames$i"
  "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file "s$i.port" --chain print,render \
    --options "print.file=stderr;print.filter=glClearStencil;render.backend=egl;render.frame_dir=$PWD/frames$i" \
    >"s$i.log" 2>&1 </dev/null &
  it_pids+=("$!")
done
for i in 0 1 2; do
  for _ in $(seq 500); do
    [ -s "s$i.port" ] && break
    sleep 0.1
  done
  [ -s "s$i.port" ] || { show_tail "s$i.log"; fail "crserver $i did not start"; }
  SERVERS+="${SERVERS:+,}$(cat "s$i.port")"
done
say "3 servers: $SERVERS"

TILES="0:0,0,64,64/1:64,0,64,64/2:0,64,64,64/0:64,64,64,64"
faked tilesort "tilesort.servers=$SERVERS;tilesort.tiles=$TILES"
pids=()
for r in 0 1 2; do
  CR_RANK=$r CR_SIZE=3 timeout -k 5 200 "${FAKED[@]}" "$RANKS" --scenario barrier \
    >"r$r.out" 2>"r$r.err" &
  pids+=("$!")
done
for r in "${!pids[@]}"; do
  wait "${pids[$r]}"
  check_exit $? ok "rank $r" || show_tail "r$r.err"
done
# The servers log as they run; stop them so that everything is written.
it_cleanup
for i in 0 1 2; do grep -o 'glClearStencil([0-9]*)' "s$i.log" | tr -dc '0-9\n' >"s$i.order"; done

python3 - s0.order s1.order s2.order <<'PY' || soft_fail "a server ran a marker past a barrier too early, or lost a stream"
import sys
bad = False
for path, streams in zip(sys.argv[1:], (2, 1, 1)):
    order = [int(l) for l in open(path) if l.strip()]
    for k in range(3):
        before = [i for i, m in enumerate(order) if m % 1000 == 10 + k]
        after = [i for i, m in enumerate(order) if m % 1000 == 20 + k]
        if len(before) != 3 * streams or len(after) != 3 * streams:
            print("%s round %d: %d and %d markers, expected %d each: %s"
                  % (path, k, len(before), len(after), 3 * streams, order))
            bad = True
        elif max(before) > min(after):
            print("%s round %d: a marker after the barrier ran first: %s" % (path, k, order))
            bad = True
    if not bad:
        print("%s: barrier order ok for %d stream(s) per rank" % (path, streams))
sys.exit(1 if bad else 0)
PY

finish
