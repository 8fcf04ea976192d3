# The flight simulator (issue: simulator and evaluation): renders camera frames over real
# orthoimagery with terrain, trajectories, INS errors and appearance change, and writes
# flight folders. A tool, not part of the aircraft build, so it may use GDAL (through geodata).
add_library(navmark_sim STATIC
  mip_image.cc terrain.cc orthoimage.cc renderer.cc trajectory.cc ins_model.cc appearance.cc
  simulate.cc world.cc)
target_link_libraries(navmark_sim PUBLIC navmark_common navmark_geodata navmark_digest navmark_flight ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
navmark_optimize_when_sanitized(navmark_sim)
