# Fine-tracking estimators (dissertation ch. V): 6-DoF P3P and 3-DoF 2-point solvers in
# LO-RANSAC, Ceres refinement with landmark uncertainty, covariance.
add_library(navmark_client_pose STATIC correspondence.cc absolute_pose.cc translation_pose.cc
  pose_refinement.cc fine_tracker.cc onboard_locator.cc keypoints.cc)
target_link_libraries(navmark_client_pose PUBLIC navmark_client navmark_common opencv_core opencv_calib3d opencv_features2d
  Ceres::ceres)
target_include_directories(navmark_client_pose SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
