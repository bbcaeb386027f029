#!/bin/bash
# crlaunch starts a server on another host over real ssh: an sshd of this test's own (its
# own host key, an authorised key made here, listening on 127.0.0.2 only) stands for the
# other machine, which shares this one's paths as crlaunch expects of its hosts.
#  - the program draws through the server crlaunch started over ssh, and the server is
#    stopped when the run ends;
#  - crlaunch killed with SIGKILL: ssh's stdin closes, and the remote side stops the server,
#    so no process is left behind.
source "$(dirname "$0")/lib.sh"
setup launch_ssh
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
require_file "$TESSERA_CRLAUNCH" "$TESSERA_CRSERVER" "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP"
require_cmd ssh ssh-keygen python3
[ -x /usr/sbin/sshd ] || skip "openssh-server is not installed"
# sshd changes to its user after the login: only root can run one that lets root in.
[ "$(id -u)" = 0 ] || skip "not root: cannot run an sshd of our own"
require_faker
start_xvfb

ssh-keygen -q -t ed25519 -N '' -f host_key -C tessera-test-host || fail "ssh-keygen failed"
ssh-keygen -q -t ed25519 -N '' -f user_key -C tessera-test-user || fail "ssh-keygen failed"
cp user_key.pub authorized_keys
mkdir -p /run/sshd  # sshd's privilege separation directory
sshd_port=""
for _ in 1 2 3; do
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.2", 0)); print(s.getsockname()[1])')
  cat >sshd_config <<EOF
ListenAddress 127.0.0.2
Port $port
HostKey $PWD/host_key
AuthorizedKeysFile $PWD/authorized_keys
PidFile $PWD/sshd.pid
PermitRootLogin prohibit-password
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
EOF
  # A relative path keeps this directory out of its command line, which no_leftovers checks.
  /usr/sbin/sshd -D -e -f sshd_config >sshd.log 2>&1 </dev/null &
  it_pids+=("$!")
  for _ in $(seq 250); do
    grep -q "Server listening" sshd.log && break
    kill -0 "$!" 2>/dev/null || break
    sleep 0.1
  done
  if grep -q "Server listening" sshd.log; then
    sshd_port=$port
    break
  fi
done
[ -n "$sshd_port" ] || { show_tail sshd.log; fail "our sshd did not start"; }
SSH="ssh -o BatchMode=yes -p $sshd_port -i $PWD/user_key -o StrictHostKeyChecking=no"
SSH+=" -o UserKnownHostsFile=/dev/null -o LogLevel=ERROR"
$SSH 127.0.0.2 true >ssh-check.log 2>&1 || { show_tail ssh-check.log; fail "ssh to our sshd failed"; }
say "sshd on 127.0.0.2:$sshd_port"

cat >remote.toml <<'TOML'
[[server]]
name = "far"
host = "127.0.0.2"
port = 0
TOML

timeout -k 5 100 "$TESSERA_TESTDRAW" --scene basic --out direct.png >direct.out 2>&1
check_exit $? ok "direct tessera-testdraw" || show_tail direct.out
timeout -k 5 300 "$TESSERA_CRLAUNCH" remote.toml --ssh "$SSH" --out "$PWD/remote" -- \
  "$TESSERA_TESTDRAW" --scene basic --out "$PWD/app.png" >remote.out 2>remote.err
check_exit $? ok "crlaunch with a server over ssh" || show_tail remote.err 30
check_faker_stderr remote.err
grep -q "server 'far' is ready on tcp://127.0.0.2:[0-9]" remote.err ||
  soft_fail "the server's address is not on 127.0.0.2: $(grep ready remote.err)"
grep -q "Accepted publickey for root" sshd.log || soft_fail "our sshd saw no login"
same_image direct.png app.png --diff diff-app.png
same_image direct.png remote/wall.png --diff diff-wall.png
no_leftovers "crlaunch over ssh"

say "crlaunch killed while its server runs over ssh"
"$TESSERA_CRLAUNCH" remote.toml --ssh "$SSH" --out "$PWD/killed" -- \
  "$TESSERA_TESTDRAW" --scene basic --frames 100000 --out "$PWD/killed-app.png" \
  >killed.out 2>killed.err &
launcher=$!
it_pids+=("$launcher")
for _ in $(seq 500); do
  pgrep -f -- "crserver --config.*--out $PWD/killed" >/dev/null &&
    pgrep -f -- "$PWD/killed-app.png" >/dev/null && break
  sleep 0.1
done
pgrep -f -- "crserver --config.*--out $PWD/killed" >/dev/null ||
  soft_fail "the server over ssh was not running: $(tail -n 3 killed.err)"
kill -KILL "$launcher"
wait "$launcher" 2>/dev/null
# The program is left to itself by a launcher killed so; it is this test's to stop.
pkill -TERM -f -- "$PWD/killed-app.png"
left=""
for _ in $(seq 250); do
  left=$(pgrep -af -- "crserver --config.*--out $PWD/killed")
  [ -z "$left" ] && break
  sleep 0.1
done
[ -z "$left" ] || soft_fail "the server over ssh outlived the killed crlaunch: $left"
no_leftovers "crlaunch over ssh, killed"
finish
