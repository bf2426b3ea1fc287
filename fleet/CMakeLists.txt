# The fleet's goal logic (which robot to align when, placements, the common frame, merging),
# DDS-free; its node is fleet_main.cpp.
add_library(mapalign_fleet STATIC src/tracker.cpp src/merge.cpp)
target_include_directories(mapalign_fleet PUBLIC include)
target_link_libraries(mapalign_fleet PUBLIC mapalign_core mapalign_formats
                      PRIVATE opencv_core opencv_imgproc)

# The DDS node: discovery, robot maps in, jobs to the pipeline, placements/tf_static/merged out.
add_executable(mapalign-fleet src/fleet_main.cpp)
target_link_libraries(mapalign-fleet PRIVATE mapalign_fleet mapalign_wire mapalign_interpreter)
