# The pose solvers of fine tracking (dissertation ch. V): 6-DoF P3P and 3-DoF 2-point minimal
# solvers in LO-RANSAC, and Ceres refinement with landmark uncertainty and covariance.
add_library(navmark_client_pose STATIC correspondence.cc absolute_pose.cc translation_pose.cc
  prior_pose.cc pose_refinement.cc)
target_link_libraries(navmark_client_pose PUBLIC navmark_common opencv_core opencv_calib3d
  Ceres::ceres)
target_include_directories(navmark_client_pose SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
navmark_optimize_when_sanitized(navmark_client_pose)
