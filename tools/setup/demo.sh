#!/bin/bash
# The main job: builds Tessera, then runs glxgears through the faker (print + passthrough
# SPUs) on a private Xvfb, takes a screenshot, and says where everything went.
# DEMO_SECONDS sets how long glxgears runs (default 5).
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build}"
SECONDS_TO_RUN="${DEMO_SECONDS:-5}"
OUT=out/demo

bash tools/setup/build.sh

FAKER="$REPO_ROOT/$BUILD_DIR/lib/libcrfaker.so"
[[ "$BUILD_DIR" == /* ]] && FAKER="$BUILD_DIR/lib/libcrfaker.so"
if [[ ! -f "$FAKER" ]]; then
  echo "demo: $FAKER was not built" >&2
  exit 1
fi

mkdir -p "$OUT"
rm -f "$OUT/print.log" "$OUT/screen.xwd" "$OUT/screen.png" "$OUT/window.png"

XVFB_PID=""
GEARS_PID=""
stop() {
  # Processes are stopped by the ids this script started, never by name.
  local pid
  for pid in "$GEARS_PID" "$XVFB_PID"; do
    [[ -n "$pid" ]] || continue
    if kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      # Give it a moment, then make sure.
      for _ in 1 2 3 4 5 6 7 8 9 10; do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.2
      done
      kill -9 "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null || true
  done
  GEARS_PID=""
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

LD_PRELOAD="$FAKER" CR_SPU_CHAIN=print,passthrough \
  CR_SPU_OPTIONS="print.file=$OUT/print.log" \
  glxgears >"$OUT/glxgears.log" 2>&1 </dev/null &
GEARS_PID=$!
echo "demo: glxgears running through the faker (pid $GEARS_PID) for ${SECONDS_TO_RUN}s"

# The screenshot is taken near the end so the window has been drawn many times over.
sleep "$(awk -v s="$SECONDS_TO_RUN" 'BEGIN { print (s > 1 ? s - 1 : s / 2) }')"
if ! kill -0 "$GEARS_PID" 2>/dev/null; then
  rc=0
  wait "$GEARS_PID" || rc=$?
  GEARS_PID=""
  echo "demo: glxgears exited early with status $rc; its output:" >&2
  tail -n 20 "$OUT/glxgears.log" >&2 || true
  exit 1
fi
xwd -root -silent -display "$DISPLAY" >"$OUT/screen.xwd"
geometry=$(xwininfo -display "$DISPLAY" -name glxgears 2>/dev/null |
  awk '/Absolute upper-left X/ {x=$NF} /Absolute upper-left Y/ {y=$NF}
       /Width:/ {w=$NF} /Height:/ {h=$NF} END { if (w) print x "," y "," w "," h }')
sleep "$(awk -v s="$SECONDS_TO_RUN" 'BEGIN { print (s > 1 ? 1 : s / 2) }')"
stop
echo "demo: glxgears and Xvfb stopped"

/usr/bin/python3 tools/setup/xwd2png.py "$OUT/screen.xwd" "$OUT/screen.png" >/dev/null
if [[ -n "$geometry" ]]; then
  /usr/bin/python3 tools/setup/xwd2png.py --crop "$geometry" "$OUT/screen.xwd" \
    "$OUT/window.png" >/dev/null
fi
rm -f "$OUT/screen.xwd"

echo
echo "=== demo summary ==="
echo "faker:        $FAKER"
echo "SPU chain:    print,passthrough"
if [[ -f "$OUT/print.log" ]]; then
  echo "print log:    $REPO_ROOT/$OUT/print.log ($(wc -l <"$OUT/print.log") lines)"
  echo "first distinct commands:"
  awk 'match($0, /gl[A-Z][A-Za-z0-9_]*/) { c = substr($0, RSTART, RLENGTH); if (!seen[c]++) print "  " c }' \
    "$OUT/print.log" | head -n 12
else
  echo "print log:    none written (expected $REPO_ROOT/$OUT/print.log)"
fi
echo "glxgears out: $REPO_ROOT/$OUT/glxgears.log"
grep -m 3 'frames' "$OUT/glxgears.log" | sed 's/^/  /' || true
echo "screenshot:   $REPO_ROOT/$OUT/screen.png (whole screen)"
if [[ -n "$geometry" ]]; then
  echo "window:       $REPO_ROOT/$OUT/window.png (glxgears window at $geometry)"
fi
# No log means the calls never went through the print SPU: the demo did not do its job.
if [[ ! -s "$OUT/print.log" ]]; then
  echo "demo: FAILED: the print SPU wrote nothing" >&2
  exit 1
fi
