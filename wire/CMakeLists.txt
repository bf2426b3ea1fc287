# The plain messages (messages.h, topics.h): no DDS, so that stage logic taking and returning
# them (coordinator::JobTable) links without Cyclone. mapalign_scorer for RefinedCandidate.
add_library(mapalign_messages STATIC src/messages.cpp)
target_include_directories(mapalign_messages PUBLIC include)
target_link_libraries(mapalign_messages PUBLIC mapalign_core mapalign_scorer)

# The one conversion layer between the DDS wire types (idl/mapalign.idl) and the plain types
# of core.h and messages.h, RAII wrappers for the Cyclone DDS C API, the entities of one node
# (dds_node.h), what every pipeline process shares (logging, stop signals, arguments) and the
# status sample every node publishes (status.h).
# The nodes themselves are <stage>/src/*_main.cpp.
add_library(mapalign_wire STATIC src/convert.cpp src/dds.cpp src/log.cpp src/dds_node.cpp
            src/status.cpp src/security.cpp)
target_include_directories(mapalign_wire PUBLIC include)
# status.cpp: every node's status sample carries the version.
set_source_files_properties(src/status.cpp PROPERTIES
                            COMPILE_DEFINITIONS MAPALIGN_VERSION="${PROJECT_VERSION}")
# zlib (Debian zlib1g-dev, already under libpng): maps travel deflated.
find_package(ZLIB REQUIRED)
target_link_libraries(mapalign_wire PUBLIC mapalign_messages mapalign_core mapalign_formats
                      mapalign_dds_types Threads::Threads PRIVATE ZLIB::ZLIB)

# `mapalign submit` and `mapalign launch` (tools/cmd_submit.cpp, cmd_launch.cpp) need it too.
set(MAPALIGN_CLI_EXTRA_LIBS ${MAPALIGN_CLI_EXTRA_LIBS} mapalign_wire PARENT_SCOPE)
