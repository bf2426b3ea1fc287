# libFuzzer targets (README "Safety"): -DMAPALIGN_FUZZ=ON with clang; every library is then
# built with -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt). Run them
# with fuzz/run.sh SECONDS (seed corpora: fuzz/corpus/<target>/).
function(mapalign_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  list(APPEND MAPALIGN_FUZZ_TARGETS ${name})
  set(MAPALIGN_FUZZ_TARGETS ${MAPALIGN_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

mapalign_fuzz_target(fuzz_image LIBS mapalign_formats)
mapalign_fuzz_target(fuzz_ros_yaml LIBS mapalign_formats)
mapalign_fuzz_target(fuzz_svg LIBS mapalign_formats)
mapalign_fuzz_target(fuzz_options LIBS mapalign_messages)
mapalign_fuzz_target(fuzz_samples LIBS mapalign_wire mapalign_hypothesizer mapalign_scorer)
# Writes fuzz_samples' seeds (fuzz/corpus/fuzz_samples/); not a fuzz target, not run by CI.
add_executable(make_sample_seeds make_sample_seeds.cpp)
target_link_libraries(make_sample_seeds PRIVATE mapalign_wire)
set_target_properties(make_sample_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
add_custom_target(fuzz_all DEPENDS ${MAPALIGN_FUZZ_TARGETS})
