# Orthoimage -> landmarks (§3.4): GDAL blocks, OpenCV features, PROJ/GeographicLib geodesy.
add_library(navmark_ingest STATIC
  raster_georef.cc geoid.cc dem.cc image_source.cc feature_detector.cc block_grid.cc ingest.cc)
target_link_libraries(navmark_ingest
  PUBLIC navmark_store GDAL::GDAL PROJ::proj ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(navmark_ingest SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
