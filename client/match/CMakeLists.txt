# Matching image keypoints to landmarks: binary 2-NN kernels, word-interleaved blocks, guided
# matching around projections, the scale window (§5.5.5), the onboard landmark form; and map
# templates: the frame rectified to the ground, oriented-gradient correlation.
add_library(navmark_client_match STATIC hamming_knn.cc hamming_blocks.cc scale_filter.cc
  keypoints.cc landmarks.cc guided_matcher.cc ground_rectification.cc template_matcher.cc
  template_channel_cache.cc)
target_link_libraries(navmark_client_match PUBLIC navmark_features navmark_common opencv_core
  opencv_imgproc)
target_include_directories(navmark_client_match SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# Correlation of templates: the hot loop of a template frame; -O3 vectorises it.
set_source_files_properties(template_matcher.cc PROPERTIES COMPILE_OPTIONS -O3)
