add_library(mapalign_hypothesizer STATIC src/hypothesizer.cpp src/wall_profiles.cpp
                                         src/wall_correlation.cpp)
target_include_directories(mapalign_hypothesizer PUBLIC include)
target_link_libraries(mapalign_hypothesizer PUBLIC mapalign_core PRIVATE Eigen3::Eigen opencv_core)

# The DDS node (issue 3): converts wire <-> core types and calls the stage.
add_executable(mapalign-hypothesizer src/hypothesizer_main.cpp)
target_link_libraries(mapalign-hypothesizer PRIVATE mapalign_hypothesizer mapalign_wire)
