# Selection (ScoringPlan, Select), the post-selection refinement, the embedded pipeline, and
# the distributed coordinator's decisions (JobTable: plain messages in and out, no DDS).
add_library(mapalign_coordinator STATIC src/coordinator.cpp src/job_table.cpp)
target_include_directories(mapalign_coordinator PUBLIC include)
target_link_libraries(mapalign_coordinator PUBLIC mapalign_core mapalign_hypothesizer
                      mapalign_scorer mapalign_interpreter mapalign_messages
                      PRIVATE Threads::Threads)

# The DDS node (issue 3): moves samples between DDS and the JobTable.
add_executable(mapalign-coordinator src/coordinator_main.cpp)
target_link_libraries(mapalign-coordinator PRIVATE mapalign_coordinator mapalign_wire)
