# Wide-area search (dissertation ch. IV): the search grid, the histogram filter, the binary
# inverted-file index, the eq. 83-84 likelihood and the geometric check.
add_library(navmark_client_search STATIC search_grid.cc histogram_filter.cc likelihood.cc binary_ivf.cc
  wide_area_search.cc template_search.cc)
target_link_libraries(navmark_client_search PUBLIC navmark_client_match navmark_common opencv_core
  opencv_imgproc opencv_calib3d)
target_include_directories(navmark_client_search SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
