# Live on board: the INS's lines in, frames as they appear, NMEA 0183 out (POSIX sockets,
# inotify, pseudo-terminals; no library beyond the navigator's).
add_library(navmark_client_live STATIC nmea.cc ins_line.cc udp.cc nmea_sink.cc frame_folder.cc
  ins_buffer.cc nmea_solution.cc)
target_link_libraries(navmark_client_live PUBLIC navmark_client navmark_common)
