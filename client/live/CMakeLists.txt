# Live on board: the INS's lines in, frames as they appear in a folder, NMEA 0183 out (POSIX
# sockets, inotify, pseudo-terminals; no library beyond the navigator's).
add_library(navmark_client_live STATIC nmea.cc ins_line.cc udp.cc nmea_sink.cc frame_folder.cc
  ins_buffer.cc nmea_solution.cc serial_port.cc ins_link.cc)
target_link_libraries(navmark_client_live PUBLIC navmark_client navmark_common)

# The camera through OpenCV's videoio (V4L2, GStreamer, video files), for `navmark-camera`
# alone: Debian's videoio links imgcodecs, and with it GDAL, PROJ and libpq, which
# navmark-onboard must not (tests/e2e/onboard_deps_test.sh); the grabber is its own process
# and hands frames over through the folder `fly --frames` watches.
add_library(navmark_client_camera STATIC video_camera.cc)
target_link_libraries(navmark_client_camera PUBLIC navmark_common opencv_core
  PRIVATE opencv_imgproc opencv_videoio)
