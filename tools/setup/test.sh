#!/bin/bash
# Builds Tessera, then runs its CTest suite. Exits with ctest's exit code.
# TESSERA_TEST_LABELS, when set, is a regex passed to ctest -L to run only those labels;
# unset, every test runs but the conformance run (label conformance, about 90 minutes:
# TESSERA_TEST_LABELS=conformance runs it).
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build}"

bash tools/setup/build.sh

args=(--test-dir "$BUILD_DIR" --output-on-failure -j2)
if [[ -n "${TESSERA_TEST_LABELS:-}" ]]; then
  args+=(-L "$TESSERA_TEST_LABELS")
else
  # Exactly the label: the conformance slice (conformance-slice) is part of the default run.
  args+=(-LE '^conformance$')
fi
# A test that hangs would otherwise hold CI until its 90-minute limit; tests that set their
# own TIMEOUT property keep it.
args+=(--timeout "${TESSERA_TEST_TIMEOUT:-600}")
exec ctest "${args[@]}"
