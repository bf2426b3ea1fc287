mapalign_add_test(interpreter_test
  SOURCES test_interpreter.cpp test_geometry.cpp
  LIBS mapalign_interpreter)
# The geometry helpers are internal (interpreter/src/geometry.h): tests may see them.
target_include_directories(interpreter_test PRIVATE ${CMAKE_SOURCE_DIR}/interpreter/src)
