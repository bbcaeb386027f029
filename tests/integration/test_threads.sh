#!/bin/bash
# A program drawing from three threads at once (tessera-threads: each thread its own X
# connection, window and context) through pack -> tcp -> one crserver: each thread has its
# own buffer, the buffers share the connection, and the server switches context where the
# sending thread changes. Every thread's read-back equals the direct run's exactly, and the
# server shows three windows of three frames each.
source "$(dirname "$0")/lib.sh"
setup threads
THREADS=$(dirname "$TESSERA_TESTDRAW")/tessera-threads
require_file "$THREADS" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER"
require_faker
start_xvfb

timeout -k 5 100 "$THREADS" --threads 3 --frames 3 --out direct >direct.out 2>&1
check_exit $? ok "tessera-threads direct" || show_tail direct.out
start_server frames
faked pack "pack.server=$ADDR"
timeout -k 5 150 "${FAKED[@]}" "$THREADS" --threads 3 --frames 3 --out pack >pack.out 2>pack.err
check_exit $? ok "tessera-threads through the stream" || show_tail pack.err
check_faker_stderr pack.err
for t in 0 1 2; do
  same_image "direct-$t.png" "pack-$t.png" --diff "diff-$t.png" && say "thread $t: equals direct"
done
for _ in $(seq 250); do
  [ "$(find frames -name 'frame-w*-000002.png' | wc -l)" -ge 3 ] && break
  sleep 0.1
done
n=$(find frames -name 'frame-w*-000002.png' | wc -l)
[ "$n" = 3 ] || soft_fail "the server shows $n windows with a third frame, expected 3"
finish
