# The command line. navmark_cli holds the aircraft's commands (preload, cache, locate, upload),
# shared by `navmark-onboard` (aircraft build) and `navmark` (the ground tool, which adds the
# database, ingest, simulator and evaluation commands).
add_library(navmark_cli STATIC commands.cc link.cc region_flags.cc cache_commands.cc track_flags.cc nav_flags.cc run_rows.cc locate_command.cc
  fly_command.cc replay_command.cc
  upload_command.cc)
target_link_libraries(navmark_cli PUBLIC navmark_client navmark_client_live navmark_flight CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(navmark-onboard onboard_main.cc)
target_link_libraries(navmark-onboard PRIVATE navmark_cli)

if(NOT NAVMARK_ONBOARD_ONLY)
  add_executable(navmark main.cc home.cc db_command.cc ingest_command.cc sim_command.cc
    world_command.cc eval_command.cc calibrate_command.cc maintenance_commands.cc
    coverage_command.cc)
  target_link_libraries(navmark PRIVATE navmark_cli navmark_embedded navmark_ingest navmark_compare navmark_sim
    navmark_eval navmark_calib navmark_plan nlohmann_json::nlohmann_json)
endif()

# The camera's grabber: frames from a V4L2 device, a GStreamer pipeline or a video file into the
# folder `navmark-onboard fly --frames` watches (its own process: client/live/CMakeLists.txt).
add_executable(navmark-camera camera_main.cc)
target_link_libraries(navmark-camera PRIVATE navmark_client_camera navmark_flight CLI11::CLI11)
