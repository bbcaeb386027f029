#!/bin/bash
# Installs what is missing, then configures and builds Tessera in build/ at the repo root.
# TESSERA_BUILD_DIR picks another build directory (relative to the repo root or absolute).
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$REPO_ROOT"
BUILD_DIR="${TESSERA_BUILD_DIR:-build}"

bash tools/setup/install-deps.sh

# Debian's own interpreter, not whatever python3 comes first on PATH (pyenv and the like):
# a fresh Debian 12 has only this one, so every machine generates code with the same one.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython3_EXECUTABLE=/usr/bin/python3
cmake --build "$BUILD_DIR" -j"$(nproc)"
