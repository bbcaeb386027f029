#!/bin/bash
# sanitize.sh asan|tsan [CTEST ARGS...]: builds Tessera with sanitizers in a build directory of
# its own and runs the tests under them (docs/hardening.md).
#   asan  AddressSanitizer + UndefinedBehaviorSanitizer, in build-asan: the unit and
#         integration tests.
#   tsan  ThreadSanitizer, in build-tsan: the unit tests (the server's scheduler among them)
#         and the integration tests whose servers serve several clients or threads at once.
# Extra arguments go to ctest (e.g. -R integration.gliv). TESSERA_BUILD_DIR picks another
# build directory. Exits with ctest's status.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$REPO_ROOT"

kind=${1:-}
shift || true
case "$kind" in
  asan) sanitize=address,undefined ;;
  tsan) sanitize=thread ;;
  *)
    echo "usage: bash tools/setup/sanitize.sh asan|tsan [ctest args...]" >&2
    exit 2
    ;;
esac
BUILD_DIR="${TESSERA_BUILD_DIR:-build-$kind}"

bash tools/setup/install-deps.sh

# g++, the compiler of the normal build: its runtimes are shared libraries that the faker and
# the SPU modules link (clang links them statically into executables only, so a module built
# with -Wl,--no-undefined would not link, and the faker could not be preloaded into programs
# that lack the runtime).
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_CXX_COMPILER=g++ -DCMAKE_C_COMPILER=gcc -DTESSERA_SANITIZE="$sanitize"
cmake --build "$BUILD_DIR" -j"$(nproc)"

# A report fails the test that made it: ASan and UBSan stop at the first, TSan exits non-zero.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:halt_on_error=1:strict_string_checks=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$REPO_ROOT/tools/setup/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=0:second_deadlock_stack=1:suppressions=$REPO_ROOT/tools/setup/tsan.supp}"

args=(--test-dir "$BUILD_DIR" --output-on-failure -j2 --timeout "${TESSERA_TEST_TIMEOUT:-2400}")
if [ "$kind" = asan ]; then
  exec ctest "${args[@]}" -L 'unit|integration' "$@"
fi
rc=0
ctest "${args[@]}" -L unit "$@" || rc=$?
ctest "${args[@]}" -R '^integration\.(threads|wall_barrier|volren_wall|stream)$' "$@" || rc=$?
exit $rc
