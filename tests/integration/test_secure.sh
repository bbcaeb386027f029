#!/bin/bash
# Secrets and the encrypted channel with real servers and a real program (docs/architecture.md,
# "Security"): testdraw through pack and through a 2x2 wall with a shared secret and
# encrypt=on draws what it draws directly; a wrong secret is refused and the server goes on
# serving; encrypt=on without a secret, a server reachable from other machines without a
# secret, and a secret file others can read are errors that say what to do.
source "$(dirname "$0")/lib.sh"
setup secure
require_faker
start_xvfb

head -c 32 /dev/urandom >secret
chmod 600 secret
head -c 32 /dev/urandom >wrong
chmod 600 wrong

"$TESSERA_TESTDRAW" --out direct.png >direct.log 2>&1
check_exit $? ok "testdraw directly" || fail "the direct run failed"

# start_secret_server NAME: a crserver on loopback that wants the secret; sets ADDR. Info
# messages: its log names each client's channel ("(encrypted)").
start_secret_server() {
  mkdir -p "$1"
  CR_LOG_LEVEL=info start_crserver "$1" --secret-file "$PWD/secret" \
    --options "render.frame_dir=$PWD/$1"
}

say "one server, encrypted"
start_secret_server one
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack \
  CR_SPU_OPTIONS="pack.server=$ADDR;pack.secret_file=$PWD/secret;pack.encrypt=on" \
  "$TESSERA_TESTDRAW" --out one.png >one.out 2>&1
check_exit $? ok "testdraw through an encrypted stream" && same_image direct.png one.png
expect_lines one.log "client 1 .*'pack' \(encrypted\)"

say "a wrong secret"
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack \
  CR_SPU_OPTIONS="pack.server=$ADDR;pack.secret_file=$PWD/wrong;pack.encrypt=on" \
  "$TESSERA_TESTDRAW" --out wrong.png >wrong.out 2>&1
[ $? != 0 ] || soft_fail "testdraw with the wrong secret exited 0"
expect_lines wrong.out "authentication failed"
# The server goes on: the right secret still gets in.
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack \
  CR_SPU_OPTIONS="pack.server=$ADDR;pack.secret_file=$PWD/secret" \
  "$TESSERA_TESTDRAW" --out after.png >after.out 2>&1
check_exit $? ok "testdraw after a refused client" && same_image direct.png after.png

say "encrypt=on without a secret"
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=pack CR_SPU_OPTIONS="pack.server=$ADDR;pack.encrypt=on" \
  "$TESSERA_TESTDRAW" --out none.png >none.out 2>&1
[ $? != 0 ] || soft_fail "encrypt=on without a secret exited 0"
expect_lines none.out "encrypt=on needs a shared secret"

say "a 2x2 wall, encrypted"
servers=""
for i in 0 1 2 3; do
  start_secret_server "tile$i"
  servers+="${servers:+,}$ADDR"
done
LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=tilesort \
  CR_SPU_OPTIONS="tilesort.servers=$servers;tilesort.tiles=grid:2x2;tilesort.secret_file=$PWD/secret;tilesort.encrypt=on;tilesort.show=true" \
  "$TESSERA_TESTDRAW" --out wall.png >wall.out 2>&1
# Within 1: llvmpipe rounds some smooth-shaded colours by 1 when the viewport origin moves.
check_exit $? ok "testdraw through an encrypted wall" && same_image direct.png wall.png --tol 1
for i in 0 1 2 3; do expect_lines "tile$i.log" "\(encrypted\)"; done

say "refused set-ups"
# Each must end at once; the time limit only catches one that starts serving after all.
timeout -k 5 60 "$TESSERA_CRSERVER" --listen tcp://0.0.0.0:0 >open.log 2>&1 </dev/null
rc=$?
[ $rc != 0 ] && [ $rc != 124 ] || soft_fail "crserver listening on 0.0.0.0 without a secret: exit $rc"
expect_lines open.log "refusing to listen on tcp://0.0.0.0:0 without a shared secret" "--insecure"
cp secret readable
chmod 644 readable
timeout -k 5 60 "$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --secret-file "$PWD/readable" \
  >readable.log 2>&1 </dev/null
rc=$?
[ $rc != 0 ] && [ $rc != 124 ] || soft_fail "crserver with a secret file others can read: exit $rc"
expect_lines readable.log "readable.*chmod 600"
finish
