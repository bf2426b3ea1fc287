# Selection (ScoringPlan, Select), the post-selection refinement, the embedded pipeline, and
# the distributed coordinator's decisions (JobTable: plain messages in and out, no DDS).
add_library(mapalign_coordinator STATIC src/coordinator.cpp src/job_table.cpp src/journal.cpp)
target_include_directories(mapalign_coordinator PUBLIC include)
target_link_libraries(mapalign_coordinator PUBLIC mapalign_core mapalign_hypothesizer
                      mapalign_scorer mapalign_interpreter mapalign_messages
                      PRIVATE Threads::Threads)

# The journal on disk (issue 8): SQLite from Debian (libsqlite3-dev), an embedded database
# with atomic commits that survive a killed process, so a restarted coordinator resumes its
# jobs and republishes its results.
find_package(SQLite3 REQUIRED)
add_library(mapalign_journal STATIC src/sqlite_journal.cpp)
target_link_libraries(mapalign_journal PUBLIC mapalign_coordinator PRIVATE SQLite::SQLite3)

# The DDS node (issue 3): moves samples between DDS and the JobTable.
add_executable(mapalign-coordinator src/coordinator_main.cpp)
target_link_libraries(mapalign-coordinator PRIVATE mapalign_coordinator mapalign_journal
                      mapalign_wire)
