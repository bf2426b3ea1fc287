# One GoogleTest executable per stage folder; tests sit in folders mirroring the stages.
# LABELS tags every test of the executable (e.g. `ctest -L halmstad`, `ctest -LE halmstad`);
# TIMEOUT is per test in seconds (default 120), times MAPALIGN_TEST_TIMEOUT_SCALE (default 1;
# scripts/test-sanitizers.sh: 4). Every test also gets it as a macro for its own waits
# (tests/pipeline/cluster.cpp, the hostile-SVG time limits).
set(MAPALIGN_TEST_TIMEOUT_SCALE 1 CACHE STRING
    "Factor on every test timeout (slower instrumented builds)")
function(mapalign_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${MAPALIGN_TEST_TIMEOUT_SCALE}")
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} mapalign_test_support mapalign_test_scratch
                        GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MAPALIGN_HALMSTAD_DIR="${MAPALIGN_HALMSTAD_DIR}"
                             MAPALIGN_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             MAPALIGN_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             MAPALIGN_TEST_TIMEOUT_SCALE=${MAPALIGN_TEST_TIMEOUT_SCALE})
  set(props TIMEOUT ${T_TIMEOUT})
  if(T_LABELS)
    list(APPEND props LABELS "${T_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

add_subdirectory(support)
foreach(dir core configs formats interpreter hypothesizer scorer coordinator fleet cli pipeline
            interop security)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
