# The onboard tile cache, the tile client over gRPC (one server or several), and preloading a
# region.
add_library(navmark_client_cache STATIC tile_cache.cc tile_client.cc preload.cc landmark_columns.cc
  server_channel.cc
  cached_landmarks.cc)
target_link_libraries(navmark_client_cache PUBLIC navmark_common navmark_grpc PRIVATE xxhash)
