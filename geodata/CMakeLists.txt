# Georeferenced data through GDAL/PROJ: raster georeferencing, image sources, DEM, geoid.
# Ingest and the simulator both read rasters through it (ground side only).
add_library(navmark_geodata STATIC raster_georef.cc image_source.cc dem.cc geoid.cc)
target_link_libraries(navmark_geodata PUBLIC navmark_common GDAL::GDAL PROJ::proj ${OpenCV_LIBS})
target_include_directories(navmark_geodata SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
