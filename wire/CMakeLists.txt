# The one conversion layer between the DDS wire types (idl/mapalign.idl) and the plain types
# of core.h, RAII wrappers for the Cyclone DDS C API, and what every pipeline process shares
# (logging, stop signals, arguments). The nodes themselves are <stage>/src/*_main.cpp.
add_library(mapalign_wire STATIC src/convert.cpp src/dds.cpp src/log.cpp)
target_include_directories(mapalign_wire PUBLIC include)
# mapalign_scorer for RefinedCandidate, the plain type of a refinement round's results.
# zlib (Debian zlib1g-dev, already under libpng): maps travel deflated.
find_package(ZLIB REQUIRED)
target_link_libraries(mapalign_wire PUBLIC mapalign_core mapalign_formats mapalign_scorer mapalign_dds_types
                      Threads::Threads PRIVATE ZLIB::ZLIB)

# `mapalign submit` and `mapalign launch` (tools/cmd_submit.cpp, cmd_launch.cpp) need it too.
set(MAPALIGN_CLI_EXTRA_LIBS ${MAPALIGN_CLI_EXTRA_LIBS} mapalign_wire PARENT_SCOPE)
