# The onboard library (aircraft build: client/ + common/ only; never libpq or GDAL).
add_library(navmark_client STATIC camera_footprint.cc scale_filter.cc tile_cache.cc tile_client.cc preload.cc)
target_link_libraries(navmark_client PUBLIC navmark_common navmark_grpc PRIVATE xxhash)
