# The `mapalign` CLI. Reusable pieces (JSON of results, overlay, ground truth + criterion,
# the subcommand registry) are in mapalign_cli so that other executables and tests can link them.
find_package(CLI11 QUIET CONFIG)

add_library(mapalign_cli STATIC subcommand.cpp result_json.cpp overlay.cpp evaluation.cpp
                               calibration.cpp exploration.cpp)
target_include_directories(mapalign_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mapalign_cli PUBLIC mapalign_core mapalign_formats opencv_core opencv_imgproc)
if(TARGET CLI11::CLI11)
  target_link_libraries(mapalign_cli PUBLIC CLI11::CLI11)
endif()

# One cmd_*.cpp per subcommand; each registers itself (subcommand.h). The distributed
# subcommands (cmd_submit.cpp, cmd_launch.cpp) join when they exist; their libraries are
# linked through MAPALIGN_CLI_EXTRA_LIBS (a list the pipeline's CMake code may append to
# before this directory is added, or edit here).
set(MAPALIGN_CLI_SOURCES mapalign_main.cpp cmd_align.cpp cmd_interpret.cpp cmd_eval.cpp
                         cmd_merge.cpp)
foreach(extra cmd_submit.cpp cmd_launch.cpp cmd_publish.cpp cmd_results.cpp cmd_replay.cpp
              robot_publisher.cpp cmd_topics.cpp cmd_echo.cpp cmd_status.cpp discovery.cpp
              wire_json.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra})
    list(APPEND MAPALIGN_CLI_SOURCES ${extra})
  endif()
endforeach()
add_executable(mapalign ${MAPALIGN_CLI_SOURCES})
target_link_libraries(mapalign PRIVATE mapalign_cli mapalign_coordinator mapalign_interpreter
                      mapalign_fleet ${MAPALIGN_CLI_EXTRA_LIBS})

# Writes the demo pair of samples/ (run by hand; the PNGs are committed).
add_executable(mapalign_make_samples ${CMAKE_SOURCE_DIR}/samples/make_samples.cpp)
target_link_libraries(mapalign_make_samples PRIVATE mapalign_test_support)
