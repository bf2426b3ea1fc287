# Benchmarks print figures; they are built but never run by ctest.
