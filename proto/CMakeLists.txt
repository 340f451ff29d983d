# The wire messages (DESIGN §6), generated into the build tree; include "proto/zerocast.pb.h".
# Debian ships no protobuf CMake package, so this uses CMake's own FindProtobuf.
find_package(Protobuf REQUIRED)

add_library(zc_proto zerocast.proto)
add_library(zc::proto ALIAS zc_proto)
set(_zc_proto_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_zc_proto_gen}/proto)
protobuf_generate(TARGET zc_proto LANGUAGE cpp PROTOC_OUT_DIR ${_zc_proto_gen}/proto)
# SYSTEM: generated code is protoc's, not ours, and is not held to zc::warnings.
target_include_directories(zc_proto SYSTEM PUBLIC ${_zc_proto_gen})
target_link_libraries(zc_proto PUBLIC protobuf::libprotobuf)
