#!/bin/bash
# Queries a wall answers on the program's side. tessera-testdraw --scene queries sets
# enables (per texture unit too), current values, client arrays and pixel store, through
# glPushAttrib/glPopAttrib, display lists (nested, compile-and-execute, glCallLists through
# glListBase) and asks them back with glIsEnabled and glGet*. Through perf,tilesort on a wall
# where one server shows two tiles:
#  - every answer equals the direct run's (the program prints them, exactly: %a for floats);
#  - the queries of what tilesort follows cost no round trip: the perf row the program asks
#    for after them (GL_PERF_DUMP_COUNTERS_CR) has no round_trips;
#  - the queries it cannot answer (a colour of a type it does not decode, integer forms of
#    current values, state it does not follow, glCallLists of GL_FLOAT names) do go to a
#    server: the row after them has round trips, and their answers are right too.
source "$(dirname "$0")/lib.sh"
setup wall_queries
require_file "$TESSERA_TESTDRAW" "$TESSERA_CRSERVER"
require_faker
require_cmd python3
start_xvfb

timeout -k 5 100 "$TESSERA_TESTDRAW" --scene queries >direct.out 2>direct.err
check_exit $? ok "direct tessera-testdraw --scene queries" || show_tail direct.err

TILES="0:0,0,128,128/1:128,0,128,128/2:0,128,128,128/0:128,128,128,128"
start_wall wall 3
faked perf,tilesort "perf.file=$PWD/perf.jsonl;perf.every=0;tilesort.servers=$SERVERS;tilesort.tiles=$TILES"
timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene queries --perf-dump >wall.out 2>wall.err
check_exit $? ok "tessera-testdraw --scene queries on the wall" || show_tail wall.err
check_faker_stderr wall.err

answers=$(grep -c ':' direct.out)
[ "$answers" -ge 300 ] || soft_fail "the direct run printed only $answers answers"
if diff direct.out wall.out >answers.diff; then
  say "all $answers answers through the wall equal the direct run's"
else
  soft_fail "the wall's answers differ from the direct run's:"
  head -n 20 answers.diff
fi

require_log perf.jsonl && {
  python3 - perf.jsonl <<'PY' || soft_fail "the perf rows do not show the queries answered locally"
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
asked = [r for r in rows if r["trigger"] == "request"]
if len(asked) != 3:
    sys.exit("expected 3 requested rows, got %d" % len(asked))
local_rt = asked[1]["counters"].get("round_trips", 0)
remote_rt = asked[2]["counters"].get("round_trips", 0)
local_calls = asked[1]["counters"].get("calls.total", 0)
print("queries answered by tilesort: %d calls, %d round trips; queries asked: %d round trips"
      % (local_calls, local_rt, remote_rt))
if local_calls < 1000:
    sys.exit("the row of the local queries counts only %d calls" % local_calls)
if local_rt != 0:
    sys.exit("queries tilesort follows made %d round trips" % local_rt)
if remote_rt < 5:
    sys.exit("queries tilesort cannot answer made only %d round trips" % remote_rt)
PY
}

finish
