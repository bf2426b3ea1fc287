# The distributed pipeline. wire_test: the conversion layer alone (fast). pipeline_test: real
# node processes and `mapalign submit` over loopback DDS (configs/cyclonedds/loopback.xml),
# each test on its own domain id (41..59, 70..79) so that they run in parallel. `ctest -L pipeline`.
mapalign_add_test(wire_test SOURCES test_convert.cpp LIBS mapalign_wire)
mapalign_add_test(pipeline_test SOURCES cluster.cpp test_pipeline.cpp test_fleet.cpp test_faults.cpp
                  LIBS mapalign_wire mapalign_cli LABELS pipeline TIMEOUT 90)
add_dependencies(pipeline_test mapalign mapalign-interpreter mapalign-hypothesizer
                 mapalign-scorer mapalign-coordinator mapalign-fleet)
