#!/bin/bash
# Builds Tessera and runs every benchmark (build/bin/bench_*), one after the other.
# Arguments are handed to each benchmark, e.g. `bench/run.sh --reps 11`.
# Numbers depend on the machine and its load: they are read by people, never asserted on.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build}"

bash tools/setup/build.sh

shopt -s nullglob
# The compiled benchmarks, then the scripted ones (bench/bench_*.sh: whole programs).
benches=("$BUILD_DIR"/bin/bench_* "$REPO_ROOT"/bench/bench_*.sh)
if ((${#benches[@]} == 0)); then
  echo "bench/run.sh: no benchmark in $BUILD_DIR/bin" >&2
  exit 1
fi
status=0
for b in "${benches[@]}"; do
  echo "== $(basename "$b")"
  if [[ "$b" == *.sh ]]; then
    TESSERA_BUILD_DIR="$BUILD_DIR" bash "$b" || status=$?
  else
    [[ -x "$b" ]] || continue
    "$b" "$@" || status=$?
  fi
done
exit "$status"
