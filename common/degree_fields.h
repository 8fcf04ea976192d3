// The rows of the flight and run folders (and the INS sample) keep positions and attitudes in
// degrees and covariances per NED axis under the same field names: lat_deg, lon_deg, height_m;
// roll_deg, pitch_deg, yaw_deg; var_n_m2, var_e_m2, var_d_m2, cov_ne_m2. One place converts
// the navigation types (radians, matrices) into them.
#pragma once

#include <Eigen/Core>

#include "common/attitude.h"
#include "common/geodesy.h"

namespace navmark::common {

template <typename Row>
void SetPositionDeg(const Geodetic& g, Row* row) {
  row->lat_deg = RadToDeg(g.lat);
  row->lon_deg = RadToDeg(g.lon);
  row->height_m = g.height;
}

template <typename Row>
void SetAttitudeDeg(const Attitude& a, Row* row) {
  row->roll_deg = RadToDeg(a.roll);
  row->pitch_deg = RadToDeg(a.pitch);
  row->yaw_deg = RadToDeg(a.yaw);
}

// The variances of the NED axes and the north-east covariance (m^2).
template <typename Row>
void SetNedCovariance(const Eigen::Matrix3d& cov_ned, Row* row) {
  row->var_n_m2 = cov_ned(0, 0);
  row->var_e_m2 = cov_ned(1, 1);
  row->var_d_m2 = cov_ned(2, 2);
  row->cov_ne_m2 = cov_ned(0, 1);
}

}  // namespace navmark::common
