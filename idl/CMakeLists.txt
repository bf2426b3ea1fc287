# Protobuf: options of every stage and the result record.
set(MAPALIGN_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${MAPALIGN_PROTO_OUT})
add_library(mapalign_proto STATIC mapalign.proto)
protobuf_generate(TARGET mapalign_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${MAPALIGN_PROTO_OUT} APPEND_PATH)
target_include_directories(mapalign_proto SYSTEM PUBLIC ${MAPALIGN_PROTO_OUT})
target_link_libraries(mapalign_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to keep warning-free.
target_compile_options(mapalign_proto PRIVATE -Wno-error)

# DDS: the wire types of the distributed pipeline, compiled by idlc (mapalign.c/.h); the
# generated .c is compiled once, here, and wrapped by wire/ (the only code that includes it).
# ros2.idl: the ROS 2 messages of the fleet (maps in, frames and the merged map out).
idlc_generate(TARGET mapalign_idl FILES mapalign.idl ros2.idl)
add_library(mapalign_dds_types STATIC ${CMAKE_CURRENT_BINARY_DIR}/mapalign.c
                                      ${CMAKE_CURRENT_BINARY_DIR}/ros2.c)
add_dependencies(mapalign_dds_types mapalign_idl_generate)
target_include_directories(mapalign_dds_types SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(mapalign_dds_types PUBLIC CycloneDDS::ddsc)
target_compile_options(mapalign_dds_types PRIVATE -Wno-error)
