# Benchmarks print figures; they are built but never run by ctest.
# align_bench: per-stage times of `mapalign align` over a data directory (default: the Halmstad
# maps), medians per environment against the targets, peak RSS.
add_executable(align_bench align_bench.cpp)
target_link_libraries(align_bench PRIVATE mapalign_cli mapalign_coordinator mapalign_interpreter)
target_compile_definitions(align_bench PRIVATE MAPALIGN_HALMSTAD_DIR="${MAPALIGN_HALMSTAD_DIR}")
