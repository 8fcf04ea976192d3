# The wire contract. Generated code lives in the build tree only.
add_library(navmark_proto STATIC navmark/v1/common.proto)
target_link_libraries(navmark_proto PUBLIC protobuf::libprotobuf)
target_include_directories(navmark_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET navmark_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
