#!/usr/bin/env bash
# Builds (Release, build/) and runs the whole test suite. The tests on the real maps run when
# ../shared/halmstad/gt.json exists (or -DMAPALIGN_HALMSTAD_DIR=...) and are skipped otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-$(nproc)}"
if [[ ! -f build/CMakeCache.txt ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j"${JOBS}"
ctest --test-dir build --output-on-failure -j2
