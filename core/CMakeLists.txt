add_library(mapalign_core STATIC src/core.cpp src/options.cpp)
target_include_directories(mapalign_core PUBLIC include)
target_link_libraries(mapalign_core PUBLIC mapalign_proto)
