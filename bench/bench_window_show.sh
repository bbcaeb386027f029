#!/bin/bash
# What showing the picture in the program's own window costs (pack.show, tilesort.show):
# glxgears for a fixed number of frames (CR_FRAMES) through one server and through a 2x2
# wall, with show off and on, alternating, REPS times each; prints frames a second and the
# ratio on/off measured in the same run (the machine's load moves both alike).
#   bash bench/bench_window_show.sh [--reps N] [--frames N] [--size WxH]
# Needs a build (TESSERA_BUILD_DIR, default build/), Xvfb and glxgears (mesa-utils).
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR=$(cd "${TESSERA_BUILD_DIR:-$REPO_ROOT/build}" && pwd)
reps=3 frames=300 size=600x600
while (($#)); do
  case "$1" in
    --reps) reps=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    *) echo "bench_window_show: unknown argument '$1' (--reps N, --frames N, --size WxH)" >&2
       exit 2 ;;
  esac
done
for f in "$BUILD_DIR/bin/crserver" "$BUILD_DIR/lib/libcrfaker.so"; do
  [[ -e "$f" ]] || { echo "bench_window_show: $f is missing; build first" >&2; exit 1; }
done
command -v glxgears >/dev/null && command -v Xvfb >/dev/null ||
  { echo "bench_window_show: needs glxgears and Xvfb" >&2; exit 1; }

work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp -noreset 3>"$work/display" \
  >/dev/null 2>&1 </dev/null &
pids+=($!)
for _ in $(seq 100); do [[ -s "$work/display" ]] && break; sleep 0.1; done
export DISPLAY=:$(head -n1 "$work/display")

server() {
  "$BUILD_DIR/bin/crserver" --listen tcp://127.0.0.1:0 --port-file "$work/$1.port" \
    >"$work/$1.log" 2>&1 </dev/null &
  pids+=($!)
  for _ in $(seq 100); do [[ -s "$work/$1.port" ]] && break; sleep 0.1; done
  cat "$work/$1.port"
}
one=$(server one)
wall=""
for i in 0 1 2 3; do wall+="${wall:+,}$(server "w$i")"; done

w=${size%x*} h=${size#*x}
# run CHAIN OPTIONS: seconds for $frames frames of glxgears.
run() {
  local t0 t1
  t0=$(date +%s%N)
  env LD_PRELOAD="$BUILD_DIR/lib/libcrfaker.so" CR_SPU_DIR="$BUILD_DIR/lib/spu" \
    CR_SPU_CHAIN="$1" CR_SPU_OPTIONS="$2" CR_FRAMES="$frames" CR_LOG_LEVEL=error \
    glxgears -geometry "${w}x${h}+0+0" >/dev/null 2>&1 </dev/null
  t1=$(date +%s%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f\n", (b - a) / 1e9 }'
}

report() {
  local name=$1 off=$2 on=$3
  python3 - "$name" "$frames" "$off" "$on" <<'EOF'
import statistics, sys
name, frames = sys.argv[1], int(sys.argv[2])
off = [float(x) for x in sys.argv[3].split()]
on = [float(x) for x in sys.argv[4].split()]
fo, fn = frames / statistics.median(off), frames / statistics.median(on)
print(f"{name:<10} show off {fo:8.1f} frames/s   show on {fn:8.1f} frames/s   "
      f"on/off {fn / fo:5.3f}")
EOF
}

echo "glxgears ${w}x${h}, $frames frames, median of $reps runs each"
for target in one wall; do
  off="" on=""
  for _ in $(seq "$reps"); do
    if [[ $target == one ]]; then
      off+=" $(run pack "pack.server=$one;pack.show=false")"
      on+=" $(run pack "pack.server=$one;pack.show=true")"
    else
      t="tilesort.servers=$wall;tilesort.tiles=grid:2x2"
      off+=" $(run tilesort "$t;tilesort.show=false")"
      on+=" $(run tilesort "$t;tilesort.show=true")"
    fi
  done
  report "$target" "$off" "$on"
done
