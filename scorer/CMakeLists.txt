add_library(mapalign_scorer STATIC src/scorer.cpp src/clip.cpp)
target_include_directories(mapalign_scorer PUBLIC include)
target_link_libraries(mapalign_scorer PUBLIC mapalign_core PRIVATE Threads::Threads)
