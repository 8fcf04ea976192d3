# Mission planning from the server's tile surveys: coverage per tile and per footprint along a
# corridor, written as GIS layers (GDAL/OGR) and a PNG map. Ground side only.
add_library(navmark_plan STATIC coverage.cc coverage_map.cc)
target_link_libraries(navmark_plan PUBLIC navmark_common PRIVATE navmark_geodata GDAL::GDAL
  ${OpenCV_LIBS})
target_include_directories(navmark_plan SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
