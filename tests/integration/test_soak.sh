#!/bin/bash
# One server, 1000 clients that connect, draw a frame and vanish (tessera-soak: a quarter with
# BYE, a quarter by closing the socket, a quarter in the middle of a message, a quarter parked
# at a barrier nobody else reaches), while one program draws throughout. The server must end
# with the descriptors it had and about the memory it had (after a warm-up of 100 such
# clients: the allocator's and llvmpipe's first-use growth), and the program must see every
# frame it drew, its last one equal to its direct run. The barrier clients are given up by the
# watchdog once gone longer than the deadlock timeout (2 s here; server/src/scheduler.cpp).
source "$(dirname "$0")/lib.sh"
setup soak
SOAK=$(dirname "$TESSERA_TESTDRAW")/tessera-soak
require_file "$SOAK"
require_faker
start_xvfb
FRAMES=200

"$TESSERA_TESTDRAW" --out direct.png --frames $FRAMES >direct.log 2>&1
check_exit $? ok "testdraw directly" || fail "the direct run failed"

mkdir -p frames
# They vanish faster than the server gets through their streams: hundreds wait at once, more
# than the default max_clients (256), which the end of this test checks by itself.
start_crserver server --deadlock-timeout 2 --max-clients 4096 --options "render.frame_dir=$PWD/frames"
server=$SERVER_PID

fds() { ls "/proc/$server/fd" | wc -l; }
rss_kb() { awk '/^VmRSS/ { print $2 }' "/proc/$server/status"; }
threads() { ls "/proc/$server/task" | wc -l; }
# settle FDS: waits until the server holds FDS descriptors again (its vanished clients' streams
# finished or given up); a hang catcher only.
settle() {
  for _ in $(seq 1200); do
    [ "$(fds)" -le "$1" ] && return 0
    sleep 0.1
  done
  return 1
}

base_fds=$(fds)
"$SOAK" --server "$ADDR" --clients 100 >warmup.log 2>&1 || { cat warmup.log; fail "warm-up clients failed"; }
settle "$base_fds" || fail "after 100 clients the server still holds $(fds) descriptors (had $base_fds)"
base_rss=$(rss_kb)
base_threads=$(threads)
say "after the warm-up: $base_fds descriptors, $base_threads threads, $((base_rss / 1024)) MiB"

LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack CR_SPU_OPTIONS="pack.server=$ADDR" \
  "$TESSERA_TESTDRAW" --out through.png --frames $FRAMES >through.log 2>&1 &
drawer=$!
it_pids+=("$drawer")
"$SOAK" --server "$ADDR" --clients 1000 --threads 6 >soak.log 2>&1 || {
  cat soak.log
  fail "soak clients failed"
}
cat soak.log
wait "$drawer"
check_exit $? ok "testdraw through the server during the soak" || show_tail through.log

settle "$base_fds" || fail "after 1100 clients the server still holds $(fds) descriptors (had $base_fds)"
rss=$(rss_kb)
say "after 1000 more: $(fds) descriptors, $(threads) threads, $((rss / 1024)) MiB"
[ "$(threads)" -le "$base_threads" ] || soft_fail "the server has $(threads) threads, had $base_threads"
# A margin for the allocator's arenas and Mesa's caches, far below what 1000 clients' streams,
# threads and contexts would leave behind (about 0.7 GB before the fixes of this test's commit).
margin=$((base_rss / 4 + 32768))
if ldd "$TESSERA_CRSERVER" | grep -Eq 'lib(a|t)san'; then
  # A sanitizer's quarantine and shadow memory hold what the server frees, by design.
  say "the server's memory is not compared in a sanitizer build"
elif [ "$rss" -gt $((base_rss + margin)) ]; then
  soft_fail "the server grew from $((base_rss / 1024)) to $((rss / 1024)) MiB over 1000 clients"
fi

# Every frame the program drew, and its last one as directly.
every_frame frames $FRAMES "the program"
same_image direct.png through.png --diff diff-through.png
kill -0 "$server" 2>/dev/null || { show_tail server.log; fail "the server died"; }

# A server of one client at most, held by a client parked at a barrier (given up only after
# the deadlock timeout, far away): the next client is refused with the reason, and nothing
# else happens to the server.
start_crserver full --max-clients 1 --deadlock-timeout 600
"$SOAK" --server "$ADDR" --clients 1 --ending mid-barrier >full-soak.log 2>&1 ||
  { cat full-soak.log; fail "the client holding the full server failed"; }
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack CR_SPU_OPTIONS="pack.server=$ADDR" \
  "$TESSERA_TESTDRAW" --out full.png >full.out 2>&1
[ $? != 0 ] || soft_fail "a client beyond max_clients was served"
expect_lines full.out "refused the connection: the server serves 1 clients at most \(max_clients\)"
kill -0 "$SERVER_PID" 2>/dev/null || { show_tail full.log; fail "the full server died"; }
finish
