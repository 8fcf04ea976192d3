# Camera calibration and database bias from a calibration flight (dissertation §5.3.2, §5.5.1):
# the estimator over the inliers fine tracking found, and the procedure that flies the flight
# through the onboard navigator to find them; no store, no GDAL.
add_library(navmark_calib STATIC calibrate_camera.cc calibration_flight.cc)
target_link_libraries(navmark_calib PUBLIC navmark_common navmark_client Ceres::ceres)
navmark_optimize_when_sanitized(navmark_calib)
