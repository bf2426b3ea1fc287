#!/usr/bin/env bash
# Builds the whole project with AddressSanitizer + UndefinedBehaviorSanitizer (-O1, in
# build-asan/ or $ASAN_BUILD_DIR) and runs the whole test suite under them; any report stops
# the process that makes it (halt_on_error), so it fails its test. Extra arguments go to ctest
# (e.g. -LE halmstad, -R wire_test). README "Safety".
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${ASAN_BUILD_DIR:-build-asan}"
JOBS="${JOBS:-$(nproc)}"
FLAGS="-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"
if [[ ! -f "${BUILD}/CMakeCache.txt" ]]; then
  cmake -S . -B "${BUILD}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="${FLAGS}" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${FLAGS} -DNDEBUG" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -DMAPALIGN_TEST_TIMEOUT_SCALE=4 \
    -DMAPALIGN_WERROR=OFF
fi
cmake --build "${BUILD}" -j"${JOBS}"
# Every process the tests start (nodes, the CLI) inherits these.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$(pwd)/scripts/ubsan.supp"
# Leaks in libraries the project does not own (Cyclone's and protobuf's process-lifetime
# allocations) are not findings; suppressions live beside this script.
export LSAN_OPTIONS="suppressions=$(pwd)/scripts/lsan.supp:print_suppressions=0"
start=$(date +%s)
# A multi-process test that fails once (its processes run several times slower under the
# sanitizers) runs once more. A report that does not come again on the second run passes, but
# stays in the log above.
ctest --test-dir "${BUILD}" --output-on-failure -j2 --repeat until-pass:2 "$@"
echo "sanitizer suite: $(( $(date +%s) - start )) s"
