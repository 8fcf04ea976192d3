#include "sim/ins_model.h"

#include <cmath>

namespace navmark::sim {

double InsErrorModel::HorizontalVariance(double t) const {
  const double q = velocity_random_walk * velocity_random_walk;
  return initial_position_sigma_m * initial_position_sigma_m +
         std::pow(initial_velocity_sigma_mps * t, 2) +
         std::pow(accel_bias_sigma_mps2, 2) * std::pow(t, 4) / 4 + q * t * t * t / 3;
}

double InsErrorModel::HorizontalDeltaVariance(double t1, double t2) const {
  // p(t2) - p(t1) = v0 dt + b (t2^2 - t1^2) / 2 + W(t1) dt + integral_{t1}^{t2} (W - W(t1))
  const double dt = t2 - t1, q = velocity_random_walk * velocity_random_walk;
  return std::pow(initial_velocity_sigma_mps * dt, 2) +
         std::pow(accel_bias_sigma_mps2 * (t2 * t2 - t1 * t1) / 2, 2) + q * t1 * dt * dt +
         q * dt * dt * dt / 3;
}

double InsErrorModel::VerticalVariance() const {
  return baro_bias_sigma_m * baro_bias_sigma_m + baro_sigma_m * baro_sigma_m;
}

double InsErrorModel::VerticalDeltaVariance(double dt) const {
  return 2 * baro_sigma_m * baro_sigma_m * (1 - std::exp(-dt / baro_tau_s));
}

InsSimulator::InsSimulator(const InsErrorModel& model) : m_(model), rng_(model.seed) {}

InsSolution InsSimulator::Step(const TrajectorySample& truth) {
  const double q = m_.velocity_random_walk * m_.velocity_random_walk;
  double prev_t = truth.t;
  if (!started_) {
    started_ = true;
    for (int i = 0; i < 2; ++i) {
      p_[i] = m_.initial_position_sigma_m * Normal();
      v_[i] = m_.initial_velocity_sigma_mps * Normal();
      b_[i] = m_.accel_bias_sigma_mps2 * Normal();
    }
    baro_bias_ = m_.baro_bias_sigma_m * Normal();
    baro_gm_ = m_.baro_sigma_m * Normal();
    for (int i = 0; i < 3; ++i) att_[i] = m_.attitude_sigma_rad * Normal();
    // The model's clock starts at the first sample.
    t_ = 0;
    start_t_ = truth.t;
  } else {
    prev_t = t_ + start_t_;
    const double dt = truth.t - prev_t;
    if (dt > 0) {
      for (int i = 0; i < 2; ++i) {
        // Exact discretisation of the integrated Wiener process: (dv, dp) jointly Gaussian with
        // Var dv = q dt, Var dp = q dt^3 / 3, Cov = q dt^2 / 2.
        const double z1 = Normal(), z2 = Normal();
        const double dv = std::sqrt(q * dt) * z1;
        const double dp = std::sqrt(q * dt * dt * dt) * (z1 / 2 + z2 / std::sqrt(12.0));
        p_[i] += v_[i] * dt + b_[i] * dt * dt / 2 + dp;
        v_[i] += b_[i] * dt + dv;
      }
      const double a_att = std::exp(-dt / m_.attitude_tau_s);
      for (int i = 0; i < 3; ++i) {
        att_[i] = a_att * att_[i] + std::sqrt(1 - a_att * a_att) * m_.attitude_sigma_rad * Normal();
      }
      const double a_baro = std::exp(-dt / m_.baro_tau_s);
      baro_gm_ = a_baro * baro_gm_ + std::sqrt(1 - a_baro * a_baro) * m_.baro_sigma_m * Normal();
      t_ = truth.t - start_t_;
    }
  }
  InsSolution s;
  // Reported = truth + error, the error in NED at the true position (down = - height).
  const Eigen::Vector3d err(p_[0], p_[1], -(baro_bias_ + baro_gm_));
  s.position_error_ned = -err;
  const common::LocalNed ned(truth.position);
  s.position = ned.FromNed(err);
  s.attitude = {common::WrapPi(truth.attitude.roll + att_[0]), truth.attitude.pitch + att_[1],
                common::WrapPi(truth.attitude.yaw + att_[2])};
  const double hv = m_.HorizontalVariance(t_);
  s.position_cov_ned.diagonal() << hv, hv, m_.VerticalVariance();
  s.attitude_sigma.setConstant(m_.attitude_sigma_rad);
  const double t1 = prev_t - start_t_;
  const double dh = t_ > t1 ? m_.HorizontalDeltaVariance(t1, t_) : 0.0;
  s.delta_cov_ned.diagonal() << dh, dh, t_ > t1 ? m_.VerticalDeltaVariance(t_ - t1) : 0.0;
  return s;
}

}  // namespace navmark::sim
