mapalign_add_test(coordinator_test SOURCES test_selection.cpp test_scoring_plan.cpp
                  LIBS mapalign_coordinator)
# The embedded pipeline on synthetic maps warped by known similarities (runs the interpreter).
mapalign_add_test(align_synthetic_test SOURCES test_align_synthetic.cpp
                  LIBS mapalign_coordinator mapalign_interpreter)
# The coordinator's decisions (JobTable) with a fake clock and in-process scorers.
mapalign_add_test(job_table_test SOURCES test_job_table.cpp LIBS mapalign_coordinator)
# The coordinator's SQLite journal (a file in TMPDIR).
mapalign_add_test(sqlite_journal_test SOURCES test_sqlite_journal.cpp LIBS mapalign_journal)
# Confidence on generated pairs (tests/support/pair_generator.h), judged by the strict criterion.
mapalign_add_test(confidence_test SOURCES test_confidence.cpp
                  LIBS mapalign_coordinator mapalign_interpreter mapalign_cli mapalign_test_support)
