mapalign_add_test(core_test SOURCES test_transform.cpp test_polygon.cpp LIBS mapalign_core)
