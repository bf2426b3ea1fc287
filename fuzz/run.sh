#!/usr/bin/env bash
# Runs every libFuzzer target for SECONDS each (default 60) and prints executions and execs/s.
# Builds them first (clang, -DMAPALIGN_FUZZ=ON, in build-fuzz/ or $FUZZ_BUILD_DIR). The
# committed seeds (fuzz/corpus/<target>/) are copied to a working corpus in the build dir, so
# that the repository's files stay small. A finding (crash, sanitizer report, timeout, leak)
# leaves its input in the build dir's artifacts/ and makes the script exit 1.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
shift || true
BUILD="${FUZZ_BUILD_DIR:-build-fuzz}"
JOBS="${JOBS:-2}"
TARGETS=("$@")
if [[ ${#TARGETS[@]} -eq 0 ]]; then
  TARGETS=(fuzz_image fuzz_ros_yaml fuzz_svg fuzz_options fuzz_samples)
fi
if [[ ! -f "${BUILD}/CMakeCache.txt" ]]; then
  CC=clang CXX=clang++ cmake -S . -B "${BUILD}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DMAPALIGN_FUZZ=ON -DMAPALIGN_WERROR=OFF >/dev/null
fi
nice cmake --build "${BUILD}" -j"${JOBS}" --target "${TARGETS[@]}" >/dev/null
mkdir -p "${BUILD}/artifacts"
status=0
printf '%-14s %10s %8s %10s  %s\n' target executions seconds execs/s result
for t in "${TARGETS[@]}"; do
  work="${BUILD}/corpus/${t}"
  mkdir -p "${work}"
  cp -n fuzz/corpus/"${t}"/* "${work}/" 2>/dev/null || true
  log="${BUILD}/${t}.log"
  result=ok
  if ! UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
      "${BUILD}/fuzz/${t}" -max_total_time="${SECONDS_EACH}" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="${BUILD}/artifacts/${t}-" \
      "${work}" >"${log}" 2>&1; then
    result="FINDING (see ${log})"
    status=1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "${log}" | tail -1)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "${log}" | tail -1)
  runs=${runs:-0}
  secs=${secs:-${SECONDS_EACH}}
  printf '%-14s %10s %8s %10s  %s\n' "${t}" "${runs}" "${secs}" \
    "$(( runs / (secs > 0 ? secs : 1) ))" "${result}"
done
exit "${status}"
