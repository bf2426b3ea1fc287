add_library(mapalign_scorer STATIC src/scorer.cpp src/clip.cpp src/refinement.cpp)
target_include_directories(mapalign_scorer PUBLIC include)
target_link_libraries(mapalign_scorer PUBLIC mapalign_core PRIVATE Threads::Threads)

# The DDS node (issue 3): converts wire <-> core types and calls the stage.
add_executable(mapalign-scorer src/scorer_main.cpp)
target_link_libraries(mapalign-scorer PRIVATE mapalign_scorer mapalign_wire)
