# The distributed pipeline. wire_test: the conversion layer alone (fast). pipeline_test: real
# node processes and `mapalign submit` over loopback DDS (configs/cyclonedds/loopback.xml),
# each test on its own domain id (41..59, 70..79) so that they run in parallel. `ctest -L pipeline`.
mapalign_add_test(wire_test SOURCES test_convert.cpp LIBS mapalign_wire)
mapalign_add_test(pipeline_test SOURCES cluster.cpp test_pipeline.cpp test_fleet.cpp test_faults.cpp
                  LIBS mapalign_wire mapalign_cli mapalign_interpreter LABELS pipeline TIMEOUT 90)
add_dependencies(pipeline_test mapalign mapalign-interpreter mapalign-hypothesizer
                 mapalign-scorer mapalign-coordinator mapalign-fleet)
# Watching the pipeline (`mapalign topics`, `echo`, `status`) over real processes, beside a
# type of nobody's (watch_types.idl, compiled by idlc here), domains 60..69.
idlc_generate(TARGET watch_test_idl FILES watch_types.idl)
mapalign_add_test(watch_test SOURCES cluster.cpp test_watch.cpp
                  ${CMAKE_CURRENT_BINARY_DIR}/watch_types.c
                  LIBS mapalign_wire mapalign_cli LABELS pipeline TIMEOUT 120)
add_dependencies(watch_test watch_test_idl_generate mapalign mapalign-interpreter
                 mapalign-hypothesizer mapalign-scorer mapalign-coordinator)
target_include_directories(watch_test SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/watch_types.c PROPERTIES
                            COMPILE_OPTIONS -Wno-error)
# Cyclone's Internal/MaxSampleSize in the shipped configs drops oversized samples (domain 80).
mapalign_add_test(sample_size_test SOURCES test_sample_size.cpp LIBS mapalign_wire
                  LABELS pipeline TIMEOUT 60)
# Hosts as network namespaces (root only, skipped elsewhere), domains 73..74.
mapalign_add_test(hosts_test SOURCES cluster.cpp test_hosts.cpp LIBS mapalign_wire
                  LABELS pipeline TIMEOUT 90)
add_dependencies(hosts_test mapalign mapalign-interpreter mapalign-hypothesizer
                 mapalign-scorer mapalign-coordinator)
