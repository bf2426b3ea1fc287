# One GoogleTest executable per stage folder; tests sit in folders mirroring the stages.
function(mapalign_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} mapalign_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MAPALIGN_HALMSTAD_DIR="${MAPALIGN_HALMSTAD_DIR}"
                             MAPALIGN_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             MAPALIGN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(support)
foreach(dir core interpreter hypothesizer scorer coordinator tools pipeline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
