# Benchmarks print figures; they are built but never run by ctest.
# align_bench: per-stage times of `mapalign align` over a data directory (default: the Halmstad
# maps), medians per environment against the targets, peak RSS.
add_executable(align_bench align_bench.cpp)
target_link_libraries(align_bench PRIVATE mapalign_cli mapalign_coordinator mapalign_interpreter)
target_compile_definitions(align_bench PRIVATE MAPALIGN_HALMSTAD_DIR="${MAPALIGN_HALMSTAD_DIR}")

# score_bench: hypotheses and scoring throughput on synthetic arrangements (1 and 2 threads).
add_executable(score_bench score_bench.cpp)
target_link_libraries(score_bench PRIVATE mapalign_hypothesizer mapalign_scorer mapalign_test_support)

# make_pairs: generated furnished/cropped/warped pairs with exact ground truth, as a gt.json
# directory for `mapalign eval` (tests/support/pair_generator.h).
add_executable(make_pairs make_pairs.cpp)
target_link_libraries(make_pairs PRIVATE mapalign_formats mapalign_test_support)

# make_grown: the sensor maps of a ground-truth set revealed part of the way (as `replay --grow`
# does), with the same truth, as a gt.json directory for `mapalign eval`.
add_executable(make_grown make_grown.cpp)
target_link_libraries(make_grown PRIVATE mapalign_cli)

# diagnose_pairs: for each wrong pair of a ground-truth set, whether the hypothesizer, scoring
# or selection lost the right transform.
add_executable(diagnose_pairs diagnose_pairs.cpp)
target_link_libraries(diagnose_pairs PRIVATE mapalign_cli mapalign_coordinator mapalign_interpreter)

# instance_memory_bench: what Cyclone DDS keeps in a writer's process per instance key, with
# the pipeline's QoS (README "Distributed pipeline", memory).
add_executable(instance_memory_bench instance_memory_bench.cpp)
target_link_libraries(instance_memory_bench PRIVATE mapalign_dds_types)
target_compile_definitions(instance_memory_bench PRIVATE MAPALIGN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
