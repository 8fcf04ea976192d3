// What a calibration flight gives the estimator (dissertation §5.3.2): the reference pose of
// each frame (GPS on a calibration flight; the truth in simulation), and the inlier
// correspondences that fine tracking found with the nominal camera: where each landmark was
// seen, and where the database stores it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/attitude.h"
#include "common/geodesy.h"

namespace navmark::calib {

struct ReferenceFrame {
  int64_t frame = 0;          // the flight's frame number, for reports
  common::Geodetic body;      // body origin (radians, ellipsoidal height)
  common::Attitude attitude;  // body attitude
};

struct Observation {
  int frame = 0;                                            // index into the frames
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();          // where it was seen (distorted px)
  Eigen::Vector3d landmark_ecef = Eigen::Vector3d::Zero();  // as stored (biased) in the database
  int source_id = 0;  // the reference source it came from; 0 when unknown (no bias estimated)
  int64_t landmark_id = 0;
};

}  // namespace navmark::calib
