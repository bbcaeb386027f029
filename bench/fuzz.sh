#!/bin/bash
# bench/fuzz.sh [SECONDS | -runs N] [TARGET...]: builds the libFuzzer targets (tests/fuzz,
# clang-14 with ASan and UBSan, in build-fuzz/) and runs each in turn for SECONDS (default
# 60) or N inputs, starting from its corpus in tests/fuzz/corpus/TARGET. Prints, per target,
# the inputs run, the seconds taken and what it found; exits 1 if any target crashed.
# New inputs go to build-fuzz/fuzz-work/TARGET (never into the repository's corpus), crashes
# to build-fuzz/fuzz-artifacts/TARGET/ (re-run one: build-fuzz/bin/TARGET FILE).
# FUZZ_JOBS=N runs N targets at once (default 1). TESSERA_BUILD_DIR picks another build dir.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build-fuzz}"
ALL=(fuzz_framing fuzz_handshake_server fuzz_handshake_client fuzz_config fuzz_replies
  fuzz_unpacker_null fuzz_unpacker_render)

limit=(-max_total_time=60)
how="60 s"
if [ "${1:-}" = -runs ]; then
  limit=(-runs="$2")
  how="$2 inputs"
  shift 2
elif [[ "${1:-}" =~ ^[0-9]+$ ]]; then
  limit=(-max_total_time="$1")
  how="$1 s"
  shift
fi
targets=("$@")
[ ${#targets[@]} = 0 ] && targets=("${ALL[@]}")

command -v clang++-14 >/dev/null || { echo "fuzz.sh: clang++-14 is not installed (Debian clang-14)" >&2; exit 2; }
[ -e /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a ] ||
  ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || {
  echo "fuzz.sh: the libFuzzer runtime is missing: apt-get install libclang-rt-14-dev" >&2
  exit 2
}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 -DTESSERA_FUZZ=ON >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${targets[@]}"

# Tessera's warnings for every refused input would be most of the time spent; its errors are
# too (fuzz_replies: 6,800 inputs/s with them, 13,400 without), so the targets' stderr is
# closed (-close_fd_mask=2). libFuzzer keeps a copy of it for its own output and the
# sanitizers' reports, which still reach the log.
export CR_LOG_LEVEL=error
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

run_one() {
  local t=$1 work=$BUILD_DIR/fuzz-work/$1 art=$BUILD_DIR/fuzz-artifacts/$1 log=$BUILD_DIR/fuzz-logs/$1.log
  mkdir -p "$work" "$art" "$(dirname "$log")"
  local start end rc=0
  start=$(date +%s)
  "$BUILD_DIR/bin/$t" "${limit[@]}" -print_final_stats=1 -max_len=65536 -timeout=60 -close_fd_mask=2 \
    -artifact_prefix="$art/" "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1 || rc=$?
  end=$(date +%s)
  local runs crashes
  runs=$(awk '/stat::number_of_executed_units/ { print $2 }' "$log" | tail -n1)
  crashes=$(find "$art" -type f | wc -l)
  printf '%-24s %12s inputs %6s s  rc %s  %s artifact(s)\n' "$t" "${runs:-?}" $((end - start)) "$rc" \
    "$crashes"
  [ "$rc" = 0 ] || { grep -m3 -E "ERROR|SUMMARY|runtime error" "$log" | sed 's/^/    /'; return 1; }
}

echo "fuzzing ${targets[*]} for $how each (logs in $BUILD_DIR/fuzz-logs/)"
failed=0
jobs=${FUZZ_JOBS:-1}
pids=()
for t in "${targets[@]}"; do
  if [ "$jobs" -le 1 ]; then
    run_one "$t" || failed=1
  else
    run_one "$t" &
    pids+=($!)
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 1; done
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
exit $failed
