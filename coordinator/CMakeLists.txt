# Selection (ScoringPlan, Select), the post-selection refinement, and the embedded pipeline.
add_library(mapalign_coordinator STATIC src/coordinator.cpp)
target_include_directories(mapalign_coordinator PUBLIC include)
target_link_libraries(mapalign_coordinator PUBLIC mapalign_core mapalign_hypothesizer
                      mapalign_scorer mapalign_interpreter PRIVATE Threads::Threads)

# The DDS node (issue 3): converts wire <-> core types and calls the stage.
add_executable(mapalign-coordinator src/coordinator_main.cpp)
target_link_libraries(mapalign-coordinator PRIVATE mapalign_coordinator mapalign_wire)
