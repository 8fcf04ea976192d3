# The wire contract. Generated code lives in the build tree only.
#   navmark_proto  messages (Protobuf only: common/ may use it)
#   navmark_grpc   service stubs (gRPC: server and onboard client)

set(navmark_protos navmark/v1/common.proto navmark/v1/tiles.proto navmark/v1/observations.proto
    navmark/v1/maintenance.proto)

add_library(navmark_proto STATIC ${navmark_protos})
target_link_libraries(navmark_proto PUBLIC protobuf::libprotobuf)
target_include_directories(navmark_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET navmark_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

add_library(navmark_grpc STATIC ${navmark_protos})
target_link_libraries(navmark_grpc PUBLIC navmark_proto gRPC::grpc++)
protobuf_generate(TARGET navmark_grpc LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
