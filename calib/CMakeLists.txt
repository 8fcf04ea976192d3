# Camera calibration and database bias from a calibration flight (dissertation §5.3.2, §5.5.1):
# a ground-side estimator over the inliers fine tracking found; no store, no GDAL.
add_library(navmark_calib STATIC calibrate_camera.cc)
target_link_libraries(navmark_calib PUBLIC navmark_common Ceres::ceres)
navmark_optimize_when_sanitized(navmark_calib)
