#include "client/fusion/ins_error_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>

namespace navmark::client::fusion {
namespace {

constexpr int kPn = 0, kPe = 3, kDb = 6, kDg = 7, kAtt = 8, kMap = 11, kMapBias = 13;

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

bool Finite(const common::Geodetic& g) {
  return std::isfinite(g.lat) && std::isfinite(g.lon) && std::isfinite(g.height);
}

// Symmetric (to rounding) and positive semi-definite, every entry finite.
template <int M>
bool IsCovariance(const Eigen::Matrix<double, M, M>& c, bool definite) {
  if (!c.allFinite()) return false;
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1 + c.cwiseAbs().maxCoeff())) {
    return false;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> es(c);
  return definite ? es.eigenvalues().minCoeff() > 0 : es.eigenvalues().minCoeff() >= -1e-9;
}

}  // namespace

common::Status InsErrorSpec::Validate() const {
  for (double v : {velocity_sigma_mps, accel_bias_sigma_mps2, velocity_random_walk,
                   baro_bias_sigma_m, baro_sigma_m, attitude_sigma_rad}) {
    if (!(v >= 0) || !std::isfinite(v)) {
      return common::InvalidArgument("the INS error spec's sigmas must be finite and >= 0");
    }
  }
  if (!(baro_tau_s > 0) || !std::isfinite(baro_tau_s) || !(attitude_tau_s > 0) ||
      !std::isfinite(attitude_tau_s)) {
    return common::InvalidArgument("the INS error spec's correlation times must be > 0");
  }
  return common::OkStatus();
}

common::Status InsErrorFilter::Predict(const InsReading& ins) {
  if (!std::isfinite(ins.time_s) || !Finite(ins.position)) {
    return common::InvalidArgument("INS sample at t = " + Num(ins.time_s) +
                                   " s: time or position is not a finite number; skipped");
  }
  if (!IsCovariance<3>(ins.cov_ned, false)) {
    return common::InvalidArgument("INS sample at t = " + Num(ins.time_s) +
                                   " s: its covariance is not a symmetric positive "
                                   "semi-definite matrix of finite numbers; skipped");
  }
  if (!started_) {
    NAVMARK_RETURN_IF_ERROR(o_.ins.Validate());
    const InsErrorSpec& s = o_.ins;
    P_.setZero();
    P_(kPn, kPn) = ins.cov_ned(0, 0);
    P_(kPe, kPe) = ins.cov_ned(1, 1);
    P_(kPn, kPe) = P_(kPe, kPn) = ins.cov_ned(0, 1);
    for (int a : {kPn, kPe}) {
      P_(a + 1, a + 1) = s.velocity_sigma_mps * s.velocity_sigma_mps;
      P_(a + 2, a + 2) = s.accel_bias_sigma_mps2 * s.accel_bias_sigma_mps2;
    }
    // The reported height variance split between the bias and the Gauss-Markov part as the
    // spec splits it.
    const double b2 = s.baro_bias_sigma_m * s.baro_bias_sigma_m,
                 g2 = s.baro_sigma_m * s.baro_sigma_m;
    const double k = b2 + g2 > 0 && ins.cov_ned(2, 2) > 0 ? ins.cov_ned(2, 2) / (b2 + g2) : 1.0;
    P_(kDb, kDb) = k * b2;
    P_(kDg, kDg) = k * g2;
    for (int i = 0; i < 3; ++i)
      P_(kAtt + i, kAtt + i) = s.attitude_sigma_rad * s.attitude_sigma_rad;
    for (int i = 0; i < 2; ++i) {
      P_(kMap + i, kMap + i) = o_.map_sigma_m * o_.map_sigma_m;
      P_(kMapBias + i, kMapBias + i) = o_.map_bias_sigma_m * o_.map_bias_sigma_m;
    }
    x_.setZero();
    started_ = true;
    time_s_ = ins.time_s;
    ins_ = ins;
    return common::OkStatus();
  }
  double dt = ins.time_s - time_s_;
  if (rejoin_) {
    // After a refused jump: a sample that follows the refused one on (its own clock) rejoins.
    const double since = ins.time_s - pending_time_s_;
    if (since > 0 && since <= o_.max_step_s) {
      dt = since;
      rejoin_ = false;
    }
  }
  if (!(dt > 0) || dt > o_.max_step_s) {
    rejoin_ = true;
    pending_time_s_ = ins.time_s;
    return common::InvalidArgument(
        "INS sample at t = " + Num(ins.time_s) + " s " +
        (dt > 0 ? "is " + Num(dt) + " s after the last (more than " + Num(o_.max_step_s) +
                      " s: a clock jump or a gap)"
                : "is not after the last one (t = " + Num(time_s_) + " s: out of order)") +
        "; skipped, the solution coasts on the last sample");
  }
  // Horizontal, per axis: position, velocity, bias; the velocity random walk q integrated
  // exactly over dt.
  Eigen::Matrix<double, kN, kN> F = Eigen::Matrix<double, kN, kN>::Identity();
  Eigen::Matrix<double, kN, kN> Q = Eigen::Matrix<double, kN, kN>::Zero();
  const double q = o_.ins.velocity_random_walk * o_.ins.velocity_random_walk;
  for (int a : {kPn, kPe}) {
    F(a, a + 1) = dt;
    F(a, a + 2) = dt * dt / 2;
    F(a + 1, a + 2) = dt;
    Q(a, a) = q * dt * dt * dt / 3;
    Q(a, a + 1) = Q(a + 1, a) = q * dt * dt / 2;
    Q(a + 1, a + 1) = q * dt;
  }
  const double g = std::exp(-dt / o_.ins.baro_tau_s);
  F(kDg, kDg) = g;
  Q(kDg, kDg) = o_.ins.baro_sigma_m * o_.ins.baro_sigma_m * (1 - g * g);
  const double ga = std::exp(-dt / o_.ins.attitude_tau_s);
  for (int i = 0; i < 3; ++i) {
    F(kAtt + i, kAtt + i) = ga;
    Q(kAtt + i, kAtt + i) = o_.ins.attitude_sigma_rad * o_.ins.attitude_sigma_rad * (1 - ga * ga);
  }
  const double gm = o_.map_tau_s > 0 ? std::exp(-dt / o_.map_tau_s) : 0.0;
  for (int i = 0; i < 2; ++i) {
    F(kMap + i, kMap + i) = gm;
    Q(kMap + i, kMap + i) = o_.map_sigma_m * o_.map_sigma_m * (1 - gm * gm);
  }
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
  P_ = 0.5 * (P_ + P_.transpose());
  // On the sample's own clock from here (after a jump, the new one).
  time_s_ = ins.time_s;
  ins_ = ins;
  return common::OkStatus();
}

template <int M>
FixDecision InsErrorFilter::Apply(const Eigen::Matrix<double, M, 1>& z,
                                  const Eigen::Matrix<double, M, kN>& H,
                                  const Eigen::Matrix<double, M, M>& R, double chi2) {
  FixDecision d;
  const Eigen::Matrix<double, M, 1> y = z - H * x_;
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + R;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    d.reason = "the innovation covariance is not positive definite";
    ++refused_;
    return d;
  }
  d.mahalanobis2 = y.dot(llt.solve(y));
  // log N(y; 0, S) = -(d^2 + log det S + M log 2 pi) / 2, det S from the Cholesky factor.
  const double log_det = 2 * llt.matrixLLT().diagonal().array().log().sum();
  d.log_likelihood = -0.5 * (d.mahalanobis2 + log_det + M * std::log(2 * 3.14159265358979323846));
  if (!(d.mahalanobis2 <= chi2)) {
    d.reason = "inconsistent with the navigation solution: Mahalanobis d^2 " + Num(d.mahalanobis2) +
               " > " + Num(chi2) + " (" + Num(y.template head<2>().norm()) + " m off horizontally";
    if (M == 6) {
      d.reason += ", the attitude " +
                  Num(y.template tail<3>().cwiseAbs().maxCoeff() * 180 / 3.14159265358979323846) +
                  " deg at most";
    }
    d.reason += ")";
    ++refused_;
    return d;
  }
  Eigen::Matrix<double, kN, M> K =
      P_ * H.transpose() * llt.solve(Eigen::Matrix<double, M, M>::Identity());
  // A consider state gets no gain; the Joseph form below stays right for any gain.
  if (!o_.estimate_map) K.template middleRows<4>(kMap).setZero();
  x_ += K * y;
  // Joseph form: stays symmetric positive definite under rounding.
  const Eigen::Matrix<double, kN, kN> A = Eigen::Matrix<double, kN, kN>::Identity() - K * H;
  P_ = A * P_ * A.transpose() + K * R * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  d.used = true;
  ++used_;
  return d;
}

FixDecision InsErrorFilter::Update(const FixReading& fix) {
  FixDecision d;
  auto refuse = [&](std::string why) {
    d.reason = std::move(why);
    ++refused_;
    return d;
  };
  if (!started_) return refuse("no INS sample yet");
  if (!Finite(fix.position)) return refuse("the fix's position is not a finite number");
  if (!IsCovariance<3>(fix.cov_ned, true)) {
    return refuse("the fix's covariance is not symmetric positive definite");
  }
  if (!fix.attitude_jacobian.allFinite())
    return refuse("the fix's attitude Jacobian is not finite");
  const double floor = o_.min_fix_sigma_m * o_.min_fix_sigma_m;
  // z = reported - fix (NED at the INS position) measures the INS position error plus what
  // its attitude error did to the fix: e + J dtheta.
  const Eigen::Vector3d zp = -common::LocalNed(ins_.position).ToNed(fix.position);
  Eigen::Matrix<double, 3, kN> Hp = Eigen::Matrix<double, 3, kN>::Zero();
  Hp(0, kPn) = Hp(1, kPe) = Hp(2, kDb) = Hp(2, kDg) = 1;
  // fix = truth + map error (wandering and constant) + ...
  Hp(0, kMap) = Hp(1, kMap + 1) = Hp(0, kMapBias) = Hp(1, kMapBias + 1) = -1;
  if (!fix.measures_attitude) {
    Eigen::Matrix3d R = fix.cov_ned;
    for (int i = 0; i < 3; ++i) R(i, i) = std::max(R(i, i), floor);
    Hp.block<3, 3>(0, kAtt) = fix.attitude_jacobian;
    return Apply<3>(zp, Hp, R, o_.gate_chi2);
  }
  // The image's own pose: its attitude minus the INS's is minus the INS attitude error, so
  // INS - fix measures it directly, beside the position.
  if (!fix.attitude_minus_ins.allFinite()) return refuse("the fix's attitude is not finite");
  if (!IsCovariance<6>(fix.cov_pose, true)) {
    return refuse("the fix's pose covariance is not symmetric positive definite");
  }
  Eigen::Matrix<double, 6, 6> R = fix.cov_pose;
  for (int i = 0; i < 3; ++i) R(i, i) = std::max(R(i, i), floor);
  Eigen::Matrix<double, 6, 1> z;
  z << zp, -fix.attitude_minus_ins;
  Eigen::Matrix<double, 6, kN> H = Eigen::Matrix<double, 6, kN>::Zero();
  H.topRows<3>() = Hp;
  H.block<3, 3>(3, kAtt).setIdentity();
  return Apply<6>(z, H, R, o_.gate_chi2_attitude);
}

FixDecision InsErrorFilter::Reset(const FixReading& fix) {
  FixDecision d;
  if (!started_) d.reason = "no INS sample yet";
  if (!Finite(fix.position)) d.reason = "the fix's position is not a finite number";
  if (!IsCovariance<3>(fix.cov_ned, true)) {
    d.reason = "the fix's covariance is not symmetric positive definite";
  }
  if (!d.reason.empty()) {
    ++refused_;
    return d;
  }
  const InsErrorSpec& s = o_.ins;
  const Eigen::Vector3d z = -common::LocalNed(ins_.position).ToNed(fix.position);
  Eigen::Matrix3d R = fix.cov_ned;
  for (int i = 0; i < 3; ++i) R(i, i) = std::max(R(i, i), o_.min_fix_sigma_m * o_.min_fix_sigma_m);
  x_.setZero();
  P_.setZero();
  x_(kPn) = z.x();
  x_(kPe) = z.y();
  P_(kPn, kPn) = R(0, 0);
  P_(kPe, kPe) = R(1, 1);
  P_(kPn, kPe) = P_(kPe, kPn) = R(0, 1);
  for (int a : {kPn, kPe}) {
    P_(a + 1, a + 1) = s.velocity_sigma_mps * s.velocity_sigma_mps;
    P_(a + 2, a + 2) = s.accel_bias_sigma_mps2 * s.accel_bias_sigma_mps2;
  }
  // The height error split as the spec splits it, the whole of it measured.
  const double b2 = s.baro_bias_sigma_m * s.baro_bias_sigma_m, g2 = s.baro_sigma_m * s.baro_sigma_m;
  const double wb = b2 + g2 > 0 ? b2 / (b2 + g2) : 0.5;
  x_(kDb) = wb * z.z();
  x_(kDg) = (1 - wb) * z.z();
  P_(kDb, kDb) = wb * R(2, 2);
  P_(kDg, kDg) = (1 - wb) * R(2, 2);
  for (int i = 0; i < 3; ++i) P_(kAtt + i, kAtt + i) = s.attitude_sigma_rad * s.attitude_sigma_rad;
  for (int i = 0; i < 2; ++i) {
    P_(kMap + i, kMap + i) = o_.map_sigma_m * o_.map_sigma_m;
    P_(kMapBias + i, kMapBias + i) = o_.map_bias_sigma_m * o_.map_bias_sigma_m;
  }
  d.used = true;
  ++used_;
  return d;
}

void InsErrorFilter::SetMixedState(const State& x, const Covariance& P) {
  x_ = x;
  P_ = P;
  auto drop = [&](int first) {
    for (int i = first; i < first + 2; ++i) {
      x_(i) = 0;
      P_.row(i).setZero();
      P_.col(i).setZero();
    }
  };
  if (o_.map_bias_sigma_m == 0) drop(kMapBias);
  if (o_.map_sigma_m == 0) drop(kMap);
}

common::Geodetic InsErrorFilter::position() const {
  const Eigen::Vector3d e(x_(kPn), x_(kPe), x_(kDb) + x_(kDg));
  return common::LocalNed(ins_.position).FromNed(-e);
}

Eigen::Matrix3d InsErrorFilter::position_cov_ned() const {
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H(0, kPn) = H(1, kPe) = H(2, kDb) = H(2, kDg) = 1;
  return H * P_ * H.transpose();
}

Eigen::Vector3d InsErrorFilter::attitude_sigma() const {
  return P_.diagonal().segment<3>(kAtt).cwiseSqrt();
}

Eigen::Vector2d InsErrorFilter::map_error() const {
  return x_.segment<2>(kMap) + x_.segment<2>(kMapBias);
}

Eigen::Vector2d InsErrorFilter::map_sigma() const {
  // Of the sum: both parts and their correlation.
  Eigen::Vector2d v;
  for (int i = 0; i < 2; ++i) {
    v(i) = P_(kMap + i, kMap + i) + P_(kMapBias + i, kMapBias + i) + 2 * P_(kMap + i, kMapBias + i);
  }
  return v.cwiseMax(0).cwiseSqrt();
}

Eigen::Vector2d InsErrorFilter::velocity_sigma() const {
  return {std::sqrt(P_(kPn + 1, kPn + 1)), std::sqrt(P_(kPe + 1, kPe + 1))};
}

}  // namespace navmark::client::fusion
