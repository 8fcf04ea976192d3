// The navigation solution the aircraft uses: a bank of INS error filters (ins_error_filter.h),
// one per hypothesis of the landmark map, weighed by how well each foresaw the fixes. A map of
// the flight's own imagery agrees with it to a template's localisation; another year's is off
// by metres, slowly varying along the track. One filter cannot be right for both: estimating a
// large map error where there is none invents an offset from the fixes' noise, and a small one
// where the map is off makes the covariance a lie. The bank is the interacting multiple model
// (IMM) estimator (Blom and Bar-Shalom 1988; Bar-Shalom, Li and Kirubarajan 2001, §11.6.6):
// at each fix the members' states are mixed by the probability that the hypothesis switched
// since the last one (a member keeps only the map errors its model has: the good map's has no
// constant offset, so none mixed in from the map-off member stays in its sigma for the rest of
// the flight), each member updates from its mixed state, its probability is multiplied
// by its innovation's likelihood, and the solution is the probability-weighted mixture. Its
// covariance is the map-off member's about that mixture: the fixes tell the hypotheses apart
// by how the map's error varies along the track, never by an offset shared by every fix (the
// good map's member takes that for the INS's own error), so the sigma never claims a good map.
// With FusionOptions::adapt_map off the bank has one member and is that filter exactly.
#pragma once

#include <vector>

#include "client/fusion/ins_error_filter.h"

namespace navmark::client::fusion {

class MultipleModelFilter {
 public:
  explicit MultipleModelFilter(FusionOptions options = {});

  // As InsErrorFilter::Predict, every member the same sample.
  common::Status Predict(const InsReading& ins);
  // As InsErrorFilter::Update. A fix every member refuses changes nothing (an outlier says
  // nothing of the map); one that some member takes is used, and every member's likelihood
  // of it weighs the hypotheses (a member that refused it is the less likely for it).
  FixDecision Update(const FixReading& fix);
  // As InsErrorFilter::Reset, every member; the hypotheses start again from their prior.
  FixDecision Reset(const FixReading& fix);

  bool started() const { return combined_.started(); }
  double time_s() const { return combined_.time_s(); }
  // The mixture's position, covariance (m^2, NED), velocity, attitude and map errors, as
  // InsErrorFilter states them.
  common::Geodetic position() const { return combined_.position(); }
  Eigen::Matrix3d position_cov_ned() const { return combined_.position_cov_ned(); }
  // The mixture's own position covariance: each member's about the mixture, weighed by its
  // probability (position_cov_ned() keeps the map-off member's).
  Eigen::Matrix3d mixture_position_cov_ned() const;
  // The solution's covariance once the flight has learned how far its map is off: the
  // mixture's own, with the map's offset that every fix shares (`shared_map_sigma_m` per
  // horizontal axis: what the flight learned, track/onboard_locator.h) considered beside the
  // good map's member, which has none of its own (a consider term: Schmidt-Kalman, Simon
  // 2006, §7.5). position_cov_ned() keeps the map-off member's instead, since no run of fixes
  // shows the offset; but mixing drains that member's offset at every fix while the good map
  // is the likelier (MultipleModelFilter test: NEES 22 over a map 2 m off, 3.2 learned). With one
  // member: position_cov_ned(), whose filter carries its own offset.
  Eigen::Matrix3d position_cov_ned_learned(double shared_map_sigma_m) const;
  Eigen::Vector2d velocity_error() const { return combined_.velocity_error(); }
  Eigen::Vector2d velocity_sigma() const { return combined_.velocity_sigma(); }
  Eigen::Vector3d attitude_error() const { return combined_.attitude_error(); }
  Eigen::Vector3d attitude_sigma() const { return combined_.attitude_sigma(); }
  Eigen::Vector2d map_error() const { return combined_.map_error(); }
  Eigen::Vector2d map_sigma() const { return combined_.map_sigma(); }
  const InsReading& ins() const { return combined_.ins(); }
  // The probability that the map is off by FusionOptions::map_sigma_m rather than good (1
  // with one member: that is then the only hypothesis).
  double map_off_probability() const { return mu_.back(); }
  int fixes_used() const { return used_; }
  int fixes_refused() const { return refused_; }

 private:
  // The mixture of the members' states into combined_.
  void Combine();

  std::vector<InsErrorFilter> members_;  // good map first, when there are two
  std::vector<double> mu_;               // their probabilities
  std::vector<double> prior_;            // ... at the start and after a reset
  double switch_tau_s_ = 0;
  double mixed_at_s_ = 0;    // when the members' states were last mixed
  InsErrorFilter combined_;  // holds the mixture, for its accessors
  int used_ = 0, refused_ = 0;
};

}  // namespace navmark::client::fusion
