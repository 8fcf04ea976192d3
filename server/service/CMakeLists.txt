# gRPC services over the store: tiles, observation uploads, maintenance; auth and limits.
add_library(navmark_service STATIC
  auth.cc connection_pool.cc grpc_status.cc heap_tuning.cc request_checks.cc tile_reply_cache.cc
  read_replicas.cc tile_service.cc
  observation_service.cc
  maintenance_service.cc resume_token.cc server_builder.cc server_flags.cc)
target_link_libraries(navmark_service PUBLIC navmark_store navmark_grpc gRPC::grpc++_reflection
  CLI11::CLI11
  PRIVATE OpenSSL::Crypto)

add_executable(navmark-server main.cc)
target_link_libraries(navmark-server PRIVATE navmark_service)
