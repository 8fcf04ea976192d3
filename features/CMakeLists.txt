# Keypoint detection and description (§3.2), map templates and oriented gradients: one set of
# detectors and settings for ingest and for the aircraft, so a frame is described as its
# database was.
add_library(navmark_features STATIC feature_detector.cc descriptor_padding.cc
  channel_kind.cc oriented_gradients.cc orientation_tensor.cc template_patch.cc)
target_link_libraries(navmark_features PUBLIC navmark_common opencv_core opencv_imgproc
  opencv_features2d)
target_include_directories(navmark_features SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The per-pixel channel loops are a large share of a template frame's time; -O3 vectorises them.
set_source_files_properties(oriented_gradients.cc orientation_tensor.cc PROPERTIES
  COMPILE_OPTIONS -O3)
navmark_optimize_when_sanitized(navmark_features)
