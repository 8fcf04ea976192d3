# The `navmark` command-line front end.
add_executable(navmark main.cc home.cc link.cc db_command.cc ingest_command.cc cache_commands.cc
  sim_command.cc world_command.cc eval_command.cc locate_command.cc
  upload_command.cc)
target_link_libraries(navmark PRIVATE navmark_embedded navmark_ingest navmark_client navmark_client_pose navmark_sim navmark_eval
  CLI11::CLI11 nlohmann_json::nlohmann_json)
