# Keypoint detection and description (§3.2): one set of detectors and settings for ingest and
# for the aircraft, so a frame is described as its database was.
add_library(navmark_features STATIC feature_detector.cc descriptor_padding.cc)
target_link_libraries(navmark_features PUBLIC navmark_common opencv_core opencv_features2d)
target_include_directories(navmark_features SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
