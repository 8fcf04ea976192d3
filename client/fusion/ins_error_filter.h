// The navigation solution on board: an error-state Kalman filter over the INS solution, fed
// the INS samples and NavMark's fixes with their covariances. The state is the INS's own error
// (what it reports minus the truth), not the aircraft's motion, so the filter needs no IMU
// data and runs at whatever rate the INS samples come (Maybeck 1979, ch. 6; the "indirect"
// filter of aided inertial navigation, Groves 2013, §14.1):
//   north and east, each: position error, velocity error, accelerometer bias (constant), the
//     velocity random walk driving the velocity (a free inertial navigator's t^1.5 and t^2
//     growth);
//   down: a barometric altitude bias (constant) plus a first-order Gauss-Markov error;
//   attitude: roll, pitch and yaw errors, each first-order Gauss-Markov. A fix solved with the
//     INS attitude held (3-DoF) is off by what that attitude error does to it (J dtheta, J from
//     the camera's geometry at the fix), so each fix also measures the attitude error, and the
//     fix's slowly varying error (tens of seconds, metres at 1.5 km) is the INS's, not noise;
//     a fix that estimated its attitude gives the image's own pose, which measures the
//     attitude error directly (the INS's minus the image's), so a slowly drifting error is
//     known from many frames better than from one;
//   the map's error under the footprint, north and east, first-order Gauss-Markov: the
//     landmarks a frame sees are mostly the ones the frames before it saw, so their errors
//     (a template's localisation across years, its orthoimage's registration) stay in the
//     fixes for as long as the footprint takes to pass over them, and leave as it moves on;
//     and its part that does not wander, north and east, a random constant (one year's
//     registration against another over the whole area): no fix tells it from the INS's own
//     position error, so it stays in the solution's sigma.
// Each fix is gated by its Mahalanobis distance in the full 3-D innovation covariance before
// it is used; a fix refused says why. The fused position is the INS's minus the estimated error.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

#include "common/geodesy.h"
#include "common/status.h"

namespace navmark::client::fusion {

// The INS's error model, as its datasheet states it (defaults: a tactical-grade unit, as
// `navmark sim` models one).
struct InsErrorSpec {
  double velocity_sigma_mps = 0.05;     // at the start, per horizontal axis
  double accel_bias_sigma_mps2 = 5e-4;  // residual accelerometer bias
  double velocity_random_walk = 0.01;   // m/s/sqrt(s)
  double baro_bias_sigma_m = 10;        // of the height: constant part
  double baro_sigma_m = 3;              // Gauss-Markov part, stationary
  double baro_tau_s = 300;
  double attitude_sigma_rad = 0.1 * 3.14159265358979323846 / 180;  // per axis, stationary
  double attitude_tau_s = 60;
  common::Status Validate() const;
};

struct FusionOptions {
  InsErrorSpec ins;
  // A fix's 3-D Mahalanobis distance squared beyond this is refused: chi-square with 3 degrees
  // of freedom at 99.9 %.
  double gate_chi2 = 16.27;
  // The same for a fix that measures the attitude too (6 degrees of freedom, 99.9 %).
  double gate_chi2_attitude = 22.46;
  // A fix's sigma is at least this per axis (m), so that a fix claiming millimetres cannot
  // lock the filter. Templates over their own year's map are honest at 0.1-0.2 m; at a floor of
  // 0.5 the solution lagged the INS's growing error there (docs/aircraft.md, "Templates at the
  // frame's edge found where they are").
  double min_fix_sigma_m = 0.2;
  // The map's error under the footprint (per horizontal axis, stationary sigma, m) and how
  // long it stays (s; about the footprint's length over the ground speed).
  double map_sigma_m = 2.5;
  double map_tau_s = 30;
  // The map's offset that does not wander (per horizontal axis, m): the registration of one
  // year's imagery against another, shared by every fix over its area. A random constant the
  // fixes cannot tell from the INS's own position error, so it stays in the solution's sigma.
  double map_bias_sigma_m = 2;
  // Whether the filter estimates that error (a state its fixes update, told from the INS's
  // own error by how each varies) or only considers it (a Schmidt-Kalman "consider" state:
  // carried in the covariance, so the solution's sigma keeps it, but never estimated, so the
  // solution follows the fixes and the INS alone; Simon 2006, §7.5). Estimating helps where
  // the map really is off and wanders along the track (another year's imagery); considering,
  // where the map is good, since an offset no fix can see is not invented.
  bool estimate_map = true;
  // The navigation filter (multiple_model_filter.h) weighs two hypotheses of the map instead
  // of assuming one: a good map (its error estimated with good_map_sigma_m, about a
  // template's localisation at 1 m per pixel) and a map off by map_sigma_m (the other year's
  // imagery), the hypothesis switching at random with correlation time map_switch_tau_s, the
  // map off with probability map_off_prior at the start (a map is off until its fixes show
  // otherwise). Off: one filter, with map_sigma_m and estimate_map as set.
  bool adapt_map = true;
  double good_map_sigma_m = 0.3;
  double map_switch_tau_s = 300;
  double map_off_prior = 0.9;
  // A step in the INS's time longer than this is a clock jump (or a gap): refused, the filter
  // keeps its state and waits for the next sample.
  double max_step_s = 60;
};

// The INS solution at one time: its position and the covariance it reports (m^2, NED).
struct InsReading {
  double time_s = 0;
  common::Geodetic position;
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Zero();
};

// A fine fix: the body's position and its covariance (m^2, NED), and how the INS attitude
// error it was solved with moves it: fix - truth = -J (INS attitude - true attitude), J in
// metres per radian (roll, pitch, yaw columns; zero for a fix that solved its own attitude).
// With `measures_attitude`, the fix is the image's own pose instead (independent of the INS
// attitude, so J is zero): its attitude minus the INS's (rad, roll, pitch, yaw) and the joint
// covariance of (north, east, down; roll, pitch, yaw) in cov_pose, so it measures the INS
// attitude error directly (a 6-D update); cov_ned is then cov_pose's position block.
struct FixReading {
  common::Geodetic position;
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d attitude_jacobian = Eigen::Matrix3d::Zero();
  bool measures_attitude = false;
  Eigen::Vector3d attitude_minus_ins = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> cov_pose = Eigen::Matrix<double, 6, 6>::Zero();
};

// What became of a fix.
struct FixDecision {
  bool used = false;
  double mahalanobis2 = 0;  // d^2 of its innovation
  std::string reason;       // why it was refused
  // The log of the innovation's Gaussian density in the filter's prediction (how well the
  // filter's model foresaw the fix, used or refused); NaN for a fix that was not evaluated
  // (malformed, no INS sample, a singular innovation covariance).
  double log_likelihood = std::numeric_limits<double>::quiet_NaN();
};

class InsErrorFilter {
 public:
  explicit InsErrorFilter(FusionOptions options = {}) : o_(options) {}

  // The next INS sample. The first starts the filter with the INS's reported position
  // covariance and the spec's velocity, bias and baro uncertainties. Refused (INVALID_ARGUMENT,
  // the state untouched): a time or position that is not a finite number, a covariance that is
  // not symmetric positive semi-definite, a time not after the last one, a step longer than
  // max_step_s (the filter then restarts its clock at the next sample that follows on).
  common::Status Predict(const InsReading& ins);
  // A fix at the time of the last INS sample. Never an error: a bad fix is refused with the
  // reason (no INS sample yet, not finite, covariance not positive definite, beyond the gate).
  FixDecision Update(const FixReading& fix);

  // Starts the solution again at a fix, as the first INS sample starts it but with the fix's
  // position and covariance: for a fix known to be right that the solution refused, because
  // the INS drifted beyond its error model (the wide-area search's confirmed handover after a
  // lost lock). Refused as Update refuses a malformed fix.
  FixDecision Reset(const FixReading& fix);

  bool started() const { return started_; }
  double time_s() const { return time_s_; }
  // The fused position (the INS's minus the estimated error) and its covariance (m^2, NED).
  common::Geodetic position() const;
  Eigen::Matrix3d position_cov_ned() const;
  // The estimated INS velocity error (m/s, north and east) and its standard deviation.
  Eigen::Vector2d velocity_error() const { return {x_(1), x_(4)}; }
  Eigen::Vector2d velocity_sigma() const;
  // The estimated INS attitude error (rad, roll, pitch, yaw: the INS's minus the truth) and its
  // standard deviation.
  Eigen::Vector3d attitude_error() const { return x_.segment<3>(8); }
  Eigen::Vector3d attitude_sigma() const;
  // The last INS sample.
  const InsReading& ins() const { return ins_; }
  int fixes_used() const { return used_; }
  int fixes_refused() const { return refused_; }

  // pn vn bn pe ve be d_bias d_gm roll pitch yaw map_n map_e map_bias_n map_bias_e
  static constexpr int kN = 15;
  using State = Eigen::Matrix<double, kN, 1>;
  using Covariance = Eigen::Matrix<double, kN, kN>;

  // The estimated map error under the footprint (m, north and east: the fixes' minus the
  // truth) and its standard deviation.
  Eigen::Vector2d map_error() const;
  Eigen::Vector2d map_sigma() const;
  // The error state and its covariance, and setting them (a started filter only): for a
  // bank of filters that mixes its members' states (multiple_model_filter.h).
  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  void SetState(const State& x, const Covariance& P) {
    x_ = x;
    P_ = P;
  }
  // As SetState, for a state mixed from other hypotheses' (the IMM's mixing step): the map
  // errors this filter's model does not have (map_bias_sigma_m or map_sigma_m zero) are
  // dropped, mean and covariance, instead of kept with what the other hypotheses gave them.
  // Had the hypothesis switched to this one, its map has no such error; and since no fix tells
  // a constant offset from the INS's own error, one kept would never leave its sigma.
  void SetMixedState(const State& x, const Covariance& P);

 private:
  // The Kalman update of an M-dimensional measurement z = H x + v, v ~ N(0, R), gated at
  // chi2 (refused beyond it, with the distance).
  template <int M>
  FixDecision Apply(const Eigen::Matrix<double, M, 1>& z, const Eigen::Matrix<double, M, kN>& H,
                    const Eigen::Matrix<double, M, M>& R, double chi2);

  FusionOptions o_;
  bool started_ = false;
  bool rejoin_ = false;        // after a refused sample: one that follows it on rejoins
  double pending_time_s_ = 0;  // the refused sample's time
  double time_s_ = 0;
  InsReading ins_;
  State x_ = State::Zero();
  Covariance P_ = Covariance::Zero();
  int used_ = 0, refused_ = 0;
};

}  // namespace navmark::client::fusion
