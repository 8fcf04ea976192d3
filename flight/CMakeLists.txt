# The on-disk formats of a flight: the flight folder (frames, poses, camera) that the simulator
# writes and the aircraft reads, and the run folder that locate writes and eval reads. Frames
# are read with libpng, not OpenCV's codecs (flight/frame_image.h says why).
find_package(PNG REQUIRED)
add_library(navmark_flight STATIC flight_folder.cc camera_file.cc run_folder.cc frame_image.cc)
target_link_libraries(navmark_flight PUBLIC navmark_common opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc PNG::PNG)
target_include_directories(navmark_flight SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
