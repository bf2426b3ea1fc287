cmake_minimum_required(VERSION 3.22)
# C is required: idlc generates a .c file for the DDS types.
project(mapalign VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings are errors for our own code; third-party headers are included as SYSTEM. The
# instrumented builds (sanitizers, fuzzing) turn -Werror off: the instrumentation makes
# compilers warn about code that is fine (the Release build keeps every warning an error).
option(MAPALIGN_WERROR "Treat warnings as errors" ON)
add_compile_options(-Wall -Wextra)
if(MAPALIGN_WERROR)
  add_compile_options(-Werror)
endif()

# libFuzzer targets (fuzz/, README "Safety"): clang only, everything instrumented. Build only
# them in their own build dir: cmake --build build-fuzz --target fuzz_all.
option(MAPALIGN_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(MAPALIGN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MAPALIGN_FUZZ needs clang: CC=clang CXX=clang++ cmake ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf 3.21 REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(GTest REQUIRED)

enable_testing()
include(GoogleTest)

# Tests that need the real maps read them from here; they skip when it is absent.
set(MAPALIGN_HALMSTAD_DIR "${CMAKE_SOURCE_DIR}/../shared/halmstad" CACHE PATH
    "Directory of the Halmstad development maps (gt.json); tests skip if absent")

add_subdirectory(idl)
add_subdirectory(wire)
add_subdirectory(core)
add_subdirectory(formats)
add_subdirectory(interpreter)
add_subdirectory(hypothesizer)
add_subdirectory(scorer)
add_subdirectory(coordinator)
add_subdirectory(fleet)
add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
if(MAPALIGN_FUZZ)
  add_subdirectory(fuzz)
endif()
