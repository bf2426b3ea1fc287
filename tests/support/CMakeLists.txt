add_library(mapalign_test_support STATIC floor_plan.cpp pair_generator.cpp)
target_include_directories(mapalign_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mapalign_test_support PUBLIC mapalign_core opencv_core opencv_imgproc)
# Apart: it needs GoogleTest (to know when a test ends), which the tools and benchmarks
# linking mapalign_test_support do not have.
add_library(mapalign_test_scratch STATIC scratch_dir.cpp)
target_include_directories(mapalign_test_scratch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mapalign_test_scratch PUBLIC GTest::gtest)
