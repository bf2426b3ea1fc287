mapalign_add_test(coordinator_test SOURCES test_selection.cpp test_scoring_plan.cpp
                  LIBS mapalign_coordinator)
# The embedded pipeline on synthetic maps warped by known similarities (runs the interpreter).
mapalign_add_test(align_synthetic_test SOURCES test_align_synthetic.cpp
                  LIBS mapalign_coordinator mapalign_interpreter)
