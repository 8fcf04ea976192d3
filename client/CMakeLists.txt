# The onboard library (aircraft build: client/ + common/ only; never libpq or GDAL).
# Issue-by-issue it gains the tile cache, wide-area search, fine tracking and the recorder.
add_library(navmark_client STATIC camera_footprint.cc)
target_link_libraries(navmark_client PUBLIC navmark_common)
