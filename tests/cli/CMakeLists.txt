# The `mapalign` binary as users run it (bad input, exit codes, determinism, eval), plus the
# evaluation criterion. These tests need the binary built: ctest runs them after `cmake --build`.
mapalign_add_test(cli_test SOURCES run_command.cpp test_bad_input.cpp test_determinism.cpp
                  test_eval.cpp test_interpret.cpp test_formats.cpp
                  test_exploration.cpp
                  LIBS mapalign_cli opencv_imgcodecs)
add_dependencies(cli_test mapalign)
# The real maps (skipped when MAPALIGN_HALMSTAD_DIR/gt.json is absent): `ctest -L halmstad`.
mapalign_add_test(halmstad_regression_test SOURCES run_command.cpp test_halmstad_regression.cpp
                  LIBS mapalign_cli mapalign_coordinator mapalign_interpreter
                  LABELS halmstad TIMEOUT 900)
add_dependencies(halmstad_regression_test mapalign)
