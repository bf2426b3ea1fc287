# Map files in (PNG/PGM through core image_io, ROS map_server YAML, SVG), occupancy grids, and
# metric frames. yaml-cpp and pugixml are Debian's parsers: map_server's YAML and SVG's XML have
# enough corners (anchors, quoting, entities, namespaces) that hand-written parsing would be wrong.
find_package(yaml-cpp REQUIRED)
find_package(pugixml REQUIRED)

add_library(mapalign_formats STATIC src/load.cpp src/metric.cpp src/occupancy_grid.cpp
                                    src/ros_map_writer.cpp src/ros_yaml.cpp src/svg.cpp
                                    src/svg_path.cpp src/svg_raster.cpp src/svg_syntax.cpp)
target_include_directories(mapalign_formats PUBLIC include)
target_link_libraries(mapalign_formats PUBLIC mapalign_core
                      PRIVATE yaml-cpp pugixml::pugixml opencv_core opencv_imgproc)
