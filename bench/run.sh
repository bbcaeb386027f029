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
benches=("$BUILD_DIR"/bin/bench_*)
if ((${#benches[@]} == 0)); then
  echo "bench/run.sh: no benchmark in $BUILD_DIR/bin" >&2
  exit 1
fi
status=0
for b in "${benches[@]}"; do
  [[ -x "$b" ]] || continue
  echo "== $(basename "$b")"
  "$b" "$@" || status=$?
done
exit "$status"
