# The navigation solution on board: the INS's error estimated from fixes (error-state Kalman
# filter). Eigen and common only, so the live onboard process and `locate` share it.
add_library(navmark_client_fusion STATIC ins_error_filter.cc multiple_model_filter.cc)
target_link_libraries(navmark_client_fusion PUBLIC navmark_common)
