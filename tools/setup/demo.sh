#!/bin/bash
# The main job: builds Tessera, then runs glxgears, unmodified, on a 2x2 wall of crservers
# (conf/wall-2x2.toml: tilesort on the application side, four servers rendering with OSMesa,
# the perf SPU on both sides) under a private Xvfb for DEMO_FRAMES frames (default 60), and
# says where the assembled wall image, the perf files and crperf's plots are.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build}"
FRAMES="${DEMO_FRAMES:-60}"
OUT=out/demo

bash tools/setup/build.sh

BIN="$REPO_ROOT/$BUILD_DIR/bin"
[[ "$BUILD_DIR" == /* ]] && BIN="$BUILD_DIR/bin"
if [[ ! -x "$BIN/crlaunch" ]]; then
  echo "demo: $BIN/crlaunch was not built" >&2
  exit 1
fi

rm -rf "$OUT"
mkdir -p "$OUT"

XVFB_PID=""
stop() {
  # Processes are stopped by the ids this script started, never by name; crlaunch stops
  # its own servers and program.
  local pid=$XVFB_PID
  [[ -n "$pid" ]] || return 0
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in 1 2 3 4 5 6 7 8 9 10; do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.2
    done
    kill -9 "$pid" 2>/dev/null || true
  fi
  wait "$pid" 2>/dev/null || true
  XVFB_PID=""
}
trap stop EXIT
trap 'exit 130' INT TERM

# A display is taken if a server holds its lock or socket; another server may still grab the
# same number between the check and the start, so a server that dies at once means "next".
start_xvfb() {
  local n
  for n in $(seq 99 160); do
    [[ -e "/tmp/.X$n-lock" || -e "/tmp/.X11-unix/X$n" ]] && continue
    Xvfb ":$n" -screen 0 1280x1024x24 +extension GLX -nolisten tcp -noreset \
      >"$OUT/xvfb.log" 2>&1 &
    XVFB_PID=$!
    for _ in $(seq 50); do
      if xdpyinfo -display ":$n" >/dev/null 2>&1; then
        DISPLAY_NUM=$n
        return 0
      fi
      kill -0 "$XVFB_PID" 2>/dev/null || break
      sleep 0.1
    done
    stop
  done
  echo "demo: could not start Xvfb (see $OUT/xvfb.log)" >&2
  return 1
}

DISPLAY_NUM=""
start_xvfb
export DISPLAY=":$DISPLAY_NUM"
echo "demo: Xvfb on $DISPLAY (pid $XVFB_PID)"
echo "demo: glxgears on the 2x2 wall of conf/wall-2x2.toml for $FRAMES frames"
"$BIN/crlaunch" conf/wall-2x2.toml --frames "$FRAMES" --out "$OUT" -- glxgears 2>&1 |
  tee "$OUT/crlaunch.log"
rc=${PIPESTATUS[0]}
stop

echo
echo "=== demo summary ==="
echo "wall image:  $REPO_ROOT/$OUT/wall.png (the four tiles of the last frame, assembled)"
echo "tile frames: $REPO_ROOT/$OUT/frames/"
echo "perf files:  $(ls "$OUT"/perf-*.jsonl 2>/dev/null | sed "s|^|$REPO_ROOT/|" | tr '\n' ' ')"
echo "plots:       $(ls "$OUT"/plots/*.svg 2>/dev/null | sed "s|^|$REPO_ROOT/|" | tr '\n' ' ')"
[[ -f "$OUT/logs/crperf.log" ]] && sed 's/^/  /' "$OUT/logs/crperf.log" | head -n 8
if [[ $rc != 0 || ! -f "$OUT/wall.png" ]]; then
  echo "demo: FAILED (crlaunch status $rc; logs in $REPO_ROOT/$OUT/logs)" >&2
  exit 1
fi
