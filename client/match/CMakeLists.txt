# Matching image keypoints to landmarks: binary 2-NN kernels, word-interleaved blocks, guided
# matching around projections, the scale window (§5.5.5), the onboard landmark form.
add_library(navmark_client_match STATIC hamming_knn.cc hamming_blocks.cc scale_filter.cc
  keypoints.cc landmarks.cc guided_matcher.cc)
target_link_libraries(navmark_client_match PUBLIC navmark_features navmark_common opencv_core)
target_include_directories(navmark_client_match SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
