# DDS Security (README "Security"): a secure pipeline of real processes with the test
# credentials of configs/secure/make-test-credentials.sh (made per test run), against
# security_probe, a participant on the plain Cyclone C API that plays the intruder. Domains
# 90..97. Skipped (GTEST_SKIP) when openssl is not installed.
add_executable(security_probe security_probe.cpp)
target_link_libraries(security_probe PRIVATE mapalign_dds_types CycloneDDS::ddsc)
set_target_properties(security_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
mapalign_add_test(security_test SOURCES ../pipeline/cluster.cpp test_security.cpp
                  LIBS mapalign_wire mapalign_cli LABELS pipeline TIMEOUT 120)
target_include_directories(security_test PRIVATE ../pipeline)
add_dependencies(security_test security_probe mapalign mapalign-interpreter
                 mapalign-hypothesizer mapalign-scorer mapalign-coordinator)
# Made by the first test that needs them (configs/secure/make-test-credentials.sh).
target_compile_definitions(security_test PRIVATE
                           MAPALIGN_TEST_CREDENTIALS_DIR="${CMAKE_BINARY_DIR}/test-credentials")
