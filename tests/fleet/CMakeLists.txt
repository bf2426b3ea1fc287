mapalign_add_test(fleet_test
  SOURCES test_tracker.cpp test_merge.cpp
  LIBS mapalign_fleet)
