find_package(CGAL 5.5 REQUIRED)

add_library(mapalign_interpreter STATIC src/interpreter.cpp src/geometry.cpp
                                        src/arrangement.cpp)
target_include_directories(mapalign_interpreter PUBLIC include)
target_link_libraries(mapalign_interpreter PUBLIC mapalign_core
                      PRIVATE opencv_core opencv_imgproc CGAL::CGAL)

# The DDS node (issue 3): converts wire <-> core types and calls the stage.
add_executable(mapalign-interpreter src/interpreter_main.cpp)
target_link_libraries(mapalign-interpreter PRIVATE mapalign_interpreter mapalign_wire)
