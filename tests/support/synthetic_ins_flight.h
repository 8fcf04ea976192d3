// A synthetic flight for the navigation filters' tests: INS errors drawn from the model the
// filter assumes (a free inertial navigator's position, velocity and bias error per horizontal
// axis, a baro bias and Gauss-Markov error in height, a Gauss-Markov attitude error) and fixes
// with honest white errors.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "client/fusion/ins_error_filter.h"
#include "common/geodesy.h"

namespace navmark::client::fusion::testing_flight {

constexpr double kDt = 2;            // s between frames (0.5 Hz)
constexpr double kFixSigma = 3;      // m, per axis, honest
constexpr double kInsSigma0 = 1000;  // the INS's position sigma at the start
inline const common::Geodetic kStart{0.82, -1.73, 1980};

// The INS error as the filter models it, drawn exactly (as navmark sim draws it).
struct InsErrors {
  explicit InsErrors(uint64_t seed) : rng(seed) {
    for (int i = 0; i < 2; ++i)
      p[i] = kInsSigma0 * N(), v[i] = s.velocity_sigma_mps * N(),
      b[i] = s.accel_bias_sigma_mps2 * N();
    bias = s.baro_bias_sigma_m * N();
    gm = s.baro_sigma_m * N();
    for (double& a : att) a = s.attitude_sigma_rad * N();
  }
  double N() { return normal(rng); }
  void Step(double dt) {
    const double q = s.velocity_random_walk * s.velocity_random_walk;
    for (int i = 0; i < 2; ++i) {
      const double z1 = N(), z2 = N();
      p[i] += v[i] * dt + b[i] * dt * dt / 2 +
              std::sqrt(q * dt * dt * dt) * (z1 / 2 + z2 / std::sqrt(12.0));
      v[i] += b[i] * dt + std::sqrt(q * dt) * z1;
    }
    const double a = std::exp(-dt / s.baro_tau_s);
    gm = a * gm + std::sqrt(1 - a * a) * s.baro_sigma_m * N();
    const double g = std::exp(-dt / s.attitude_tau_s);
    for (double& x : att) x = g * x + std::sqrt(1 - g * g) * s.attitude_sigma_rad * N();
  }
  Eigen::Vector3d ned() const { return {p[0], p[1], bias + gm}; }  // reported - truth
  InsErrorSpec s;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0, 1};
  double p[2], v[2], b[2], bias = 0, gm = 0;
  double att[3];  // INS attitude minus truth (rad)
};

// A nadir camera 1,500 m up, heading psi: rolling right by d shifts a 3-DoF fix h d towards
// the left wing, pitching up by d h d backwards (fix - truth = -J dtheta), yaw nothing.
inline Eigen::Matrix3d NadirJacobian(double psi) {
  constexpr double h = 1500;
  const Eigen::Vector2d fwd(std::cos(psi), std::sin(psi)), right(-std::sin(psi), std::cos(psi));
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J.block<2, 1>(0, 0) = h * right;
  J.block<2, 1>(0, 1) = -h * fwd;
  return J;
}

struct Step {
  common::Geodetic truth;
  InsReading ins;
  FixReading fix;
};

// Flying east at 50 m/s; the INS reports truth + error with a covariance that grows as the
// filter's would; the fix is the truth plus white noise of fix_sigma and, with `turning` (a
// circle every 250 s), what the INS attitude error does to a 3-DoF fix.
inline std::vector<Step> Fly(uint64_t seed, int steps, bool turning = false,
                             double fix_sigma = kFixSigma) {
  InsErrors e(seed);
  std::mt19937_64 rng(seed * 7 + 1);
  std::normal_distribution<double> n(0, fix_sigma);
  std::vector<Step> out;
  for (int k = 0; k < steps; ++k) {
    if (k > 0) e.Step(kDt);
    Step s;
    s.truth = common::LocalNed(kStart).FromNed({0, 50 * kDt * k, 0});
    s.ins.time_s = kDt * k;
    s.ins.position = common::LocalNed(s.truth).FromNed(e.ned());
    s.ins.cov_ned =
        Eigen::Vector3d(kInsSigma0 * kInsSigma0, kInsSigma0 * kInsSigma0, 109).asDiagonal();
    Eigen::Vector3d off(n(rng), n(rng), n(rng));
    if (turning) {
      s.fix.attitude_jacobian = NadirJacobian(0.025 * kDt * k);
      off -= s.fix.attitude_jacobian * Eigen::Vector3d(e.att[0], e.att[1], e.att[2]);
    }
    s.fix.position = common::LocalNed(s.truth).FromNed(off);
    s.fix.cov_ned = Eigen::Matrix3d::Identity() * fix_sigma * fix_sigma;
    out.push_back(s);
  }
  return out;
}

// Moves each fix by the map's error under it, drawn as the filter models it: a constant of the
// options' map bias sigma plus a Gauss-Markov process of their map sigma and time.
inline void AddMapError(uint64_t seed, const FusionOptions& o, std::vector<Step>* flight) {
  std::mt19937_64 rng(seed * 13 + 5);
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector2d map(o.map_sigma_m * n(rng), o.map_sigma_m * n(rng));
  const Eigen::Vector2d bias(o.map_bias_sigma_m * n(rng), o.map_bias_sigma_m * n(rng));
  const double g = std::exp(-kDt / o.map_tau_s);
  for (size_t k = 0; k < flight->size(); ++k) {
    if (k > 0)
      map = g * map + std::sqrt(1 - g * g) * o.map_sigma_m * Eigen::Vector2d(n(rng), n(rng));
    Step& s = (*flight)[k];
    const Eigen::Vector2d off = map + bias;
    s.fix.position = common::LocalNed(s.fix.position).FromNed({off.x(), off.y(), 0});
  }
}

}  // namespace navmark::client::fusion::testing_flight
