// The navigation solution a tactical-grade INS would report during a GPS outage: the truth plus
// errors that grow like those of a free inertial navigator (uncorrected velocity and
// accelerometer bias, velocity random walk), attitude noise of about a tenth of a degree and a
// barometric altitude error. Deterministic for a seed; the covariance it reports is the exact
// covariance of the model, so a filter reading it is told the truth about its prior.
//
// Horizontal, per axis (north and east independent):
//   p(t) = p0 + v0 t + b t^2 / 2 + integral of W,  W a Wiener process of intensity q
//   Var p(t) = sp0^2 + sv0^2 t^2 + sb^2 t^4 / 4 + q t^3 / 3            (q = VRW^2)
// Vertical: a constant barometric bias plus a first-order Gauss-Markov error.
// Attitude: roll, pitch and yaw errors, each a first-order Gauss-Markov process.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "common/attitude.h"
#include "common/geodesy.h"
#include "sim/trajectory.h"

namespace navmark::sim {

struct InsErrorModel {
  double initial_position_sigma_m = 10;  // at the start of the outage, per horizontal axis
  double initial_velocity_sigma_mps = 0.05;
  double accel_bias_sigma_mps2 = 5e-4;  // ~50 ug residual bias: the t^2 growth
  double velocity_random_walk = 0.01;   // m/s/sqrt(s): the t^1.5 growth
  double attitude_sigma_rad = 0.1 * 3.14159265358979323846 / 180;  // stationary, per axis
  double attitude_tau_s = 60;
  double baro_bias_sigma_m = 10;
  double baro_sigma_m = 3;  // stationary Gauss-Markov part
  double baro_tau_s = 300;
  uint64_t seed = 1;

  // The model's exact variances.
  double HorizontalVariance(double t) const;
  // Of the change p(t2) - p(t1), per horizontal axis.
  double HorizontalDeltaVariance(double t1, double t2) const;
  double VerticalVariance() const;
  double VerticalDeltaVariance(double dt) const;
};

struct InsSolution {
  common::Geodetic position;
  common::Attitude attitude;
  Eigen::Matrix3d position_cov_ned = Eigen::Matrix3d::Zero();  // m^2
  Eigen::Vector3d attitude_sigma = Eigen::Vector3d::Zero();    // roll, pitch, yaw (rad)
  // Covariance of the reported position's change since the previous sample (m^2, NED): what
  // propagating a prior by the INS delta needs (§4.3.4).
  Eigen::Matrix3d delta_cov_ned = Eigen::Matrix3d::Zero();
  Eigen::Vector3d position_error_ned = Eigen::Vector3d::Zero();  // truth - reported, for tests
};

class InsSimulator {
 public:
  explicit InsSimulator(const InsErrorModel& model);
  // The solution at `truth.t`; times must not decrease between calls.
  InsSolution Step(const TrajectorySample& truth);

 private:
  double Normal() { return normal_(rng_); }
  InsErrorModel m_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  bool started_ = false;
  double t_ = 0;               // since the first sample
  double start_t_ = 0;         // trajectory time of the first sample
  Eigen::Vector2d p_, v_, b_;  // horizontal position error, velocity error, accel bias
  double baro_bias_ = 0, baro_gm_ = 0;
  Eigen::Vector3d att_ = Eigen::Vector3d::Zero();
};

}  // namespace navmark::sim
