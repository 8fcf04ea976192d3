# Reference sources measured against each other: one source's templates correlated with
# another's over their overlap, by the aircraft's template matcher, the offsets kept in the store.
add_library(navmark_compare STATIC template_offset.cc source_comparison.cc source_consensus.cc)
target_link_libraries(navmark_compare PUBLIC navmark_store navmark_client_match navmark_features
  navmark_common opencv_core opencv_imgproc)
target_include_directories(navmark_compare SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
