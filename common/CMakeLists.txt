# What server and client share: status, logging, tiles, geodesy, cameras, descriptor kinds,
# NavRank.
add_library(navmark_common STATIC
  status.cc log.cc number_text.cc camera.cc camera_footprint.cc camera_pose.cc attitude.cc
  atomic_file.cc tiles.cc geodesy.cc region.cc descriptor_kind.cc navrank.cc progress.cc
  ins_sample.cc)
target_include_directories(navmark_common PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(navmark_common SYSTEM PUBLIC ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(navmark_common PUBLIC Eigen3::Eigen ${GeographicLib_LIBRARIES} navmark_proto
  PRIVATE nlohmann_json::nlohmann_json)
