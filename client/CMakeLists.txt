# The onboard library (aircraft build: client/ + common/ only; never libpq or GDAL).
add_library(navmark_client STATIC camera_footprint.cc scale_filter.cc tile_cache.cc tile_client.cc preload.cc
  search_grid.cc histogram_filter.cc hamming_knn.cc hamming_blocks.cc binary_ivf.cc flight_journal.cc upload.cc wide_area_search.cc)
target_link_libraries(navmark_client PUBLIC navmark_common navmark_grpc opencv_core opencv_imgproc opencv_calib3d PRIVATE xxhash)
target_include_directories(navmark_client SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
add_subdirectory(pose)
