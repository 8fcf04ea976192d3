# Orthoimage -> landmarks (§3.4): GDAL blocks (geodata), OpenCV features (features), the store.
add_library(navmark_ingest STATIC block_grid.cc ingest.cc)
target_link_libraries(navmark_ingest
  PUBLIC navmark_store navmark_geodata navmark_features ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(navmark_ingest SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
