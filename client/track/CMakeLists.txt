# Fine tracking of one frame (dissertation ch. V): the tiles and landmarks under the prior from
# the cache, the terrain they give, matching (keypoints or templates), the pose solvers, the
# tracker's quality gates and the fix's covariance.
add_library(navmark_client_track STATIC local_frame.cc solve_fix.cc fine_tracker.cc
  template_tracker.cc terrain.cc onboard_locator.cc landmark_residuals.cc)
target_link_libraries(navmark_client_track PUBLIC navmark_client_pose navmark_client_match
  navmark_client_cache navmark_features navmark_common opencv_core Ceres::ceres)
navmark_optimize_when_sanitized(navmark_client_track)
