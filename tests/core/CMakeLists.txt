find_package(PNG REQUIRED)
mapalign_add_test(core_test SOURCES test_transform.cpp test_polygon.cpp test_image_io.cpp
                  LIBS mapalign_core PNG::PNG)
