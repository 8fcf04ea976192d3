# The `navmark` command-line front end.
add_executable(navmark main.cc home.cc db_command.cc ingest_command.cc cache_commands.cc)
target_link_libraries(navmark PRIVATE navmark_embedded navmark_ingest navmark_client CLI11::CLI11)
