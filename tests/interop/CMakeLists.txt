# Interoperability with a second DDS implementation: a Fast DDS reader (Debian's libfastrtps-dev
# 2.9, linked with nothing of ours) reads what mapalign-fleet publishes the ROS 2 way, as a ROS 2
# node on rmw_fastrtps would. Without Fast DDS nothing here is built and interop_test is absent.
find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
  message(STATUS "Fast DDS (libfastrtps-dev) not found: interop_test is not built")
  return()
endif()

add_executable(fastdds_ros_reader fastdds_ros_reader.cpp)
target_link_libraries(fastdds_ros_reader PRIVATE fastrtps fastcdr)

mapalign_add_test(interop_test SOURCES ${CMAKE_SOURCE_DIR}/tests/pipeline/cluster.cpp
                  test_fastdds.cpp LIBS mapalign_wire LABELS pipeline TIMEOUT 120)
target_include_directories(interop_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/pipeline)
add_dependencies(interop_test fastdds_ros_reader mapalign mapalign-fleet mapalign-interpreter
                 mapalign-hypothesizer mapalign-scorer mapalign-coordinator)
