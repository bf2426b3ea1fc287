mapalign_add_test(formats_test
  SOURCES test_svg.cpp test_load_map.cpp test_ros_yaml.cpp test_occupancy_grid.cpp
  LIBS mapalign_formats mapalign_interpreter)
target_include_directories(formats_test PRIVATE ${CMAKE_SOURCE_DIR}/formats/src)
