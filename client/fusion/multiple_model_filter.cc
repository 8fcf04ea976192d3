#include "client/fusion/multiple_model_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace navmark::client::fusion {
namespace {

using State = InsErrorFilter::State;
using Covariance = InsErrorFilter::Covariance;

// A probability never falls below this, so that a hypothesis the fixes left can come back
// when the map under the track changes (the switching probability does the same over time).
constexpr double kMinProbability = 1e-6;

}  // namespace

MultipleModelFilter::MultipleModelFilter(FusionOptions options) {
  if (options.adapt_map) {
    FusionOptions good = options;
    good.map_sigma_m = options.good_map_sigma_m;
    good.map_bias_sigma_m = 0;
    good.estimate_map = true;
    FusionOptions off = options;
    off.estimate_map = true;
    members_ = {InsErrorFilter(good), InsErrorFilter(off)};
    prior_ = {1 - options.map_off_prior, options.map_off_prior};
    switch_tau_s_ = options.map_switch_tau_s;
  } else {
    members_ = {InsErrorFilter(options)};
    prior_ = {1.0};
  }
  mu_ = prior_;
  combined_ = members_.front();
}

common::Status MultipleModelFilter::Predict(const InsReading& ins) {
  const bool was_started = started();
  // The members share the INS's clock and its checks, so they accept or refuse alike.
  common::Status s = common::OkStatus();
  for (InsErrorFilter& m : members_) s = m.Predict(ins);
  if (s.ok() && !was_started) mixed_at_s_ = ins.time_s;
  Combine();
  return s;
}

FixDecision MultipleModelFilter::Update(const FixReading& fix) {
  const size_t n = members_.size();
  // The hypothesis may have switched since the last mixing: a two-state Markov chain with
  // rate 1 / tau each way switches within dt with probability (1 - exp(-2 dt / tau)) / 2.
  const double dt = std::max(0.0, time_s() - mixed_at_s_);
  const double p = n > 1 && switch_tau_s_ > 0 ? 0.5 * (1 - std::exp(-2 * dt / switch_tau_s_)) : 0;
  std::vector<double> c(n, 0.0);
  std::vector<InsErrorFilter> trial = members_;
  for (size_t j = 0; j < n; ++j) {
    for (size_t i = 0; i < n; ++i) c[j] += (i == j ? 1 - p : p) * mu_[i];
    if (n == 1) break;
    State x = State::Zero();
    std::vector<double> w(n);
    for (size_t i = 0; i < n; ++i) {
      w[i] = (i == j ? 1 - p : p) * mu_[i] / c[j];
      x += w[i] * members_[i].state();
    }
    Covariance P = Covariance::Zero();
    for (size_t i = 0; i < n; ++i) {
      const State d = members_[i].state() - x;
      P += w[i] * (members_[i].covariance() + d * d.transpose());
    }
    trial[j].SetMixedState(x, 0.5 * (P + P.transpose()));
  }
  std::vector<FixDecision> d(n);
  bool any = false;
  for (size_t j = 0; j < n; ++j) {
    d[j] = trial[j].Update(fix);
    any = any || d[j].used;
  }
  const auto most_likely = [&](bool used_only) {
    size_t best = n;
    for (size_t j = 0; j < n; ++j) {
      if ((!used_only || d[j].used) && (best == n || c[j] > c[best])) best = j;
    }
    return best;
  };
  if (!any) {
    // Refused by every member: as if it had not come.
    ++refused_;
    return d[most_likely(false)];
  }
  members_ = std::move(trial);
  mixed_at_s_ = time_s();
  if (n > 1) {
    // mu_j = c_j L_j / sum, in logs so that a likelihood far below another's stays exact.
    std::vector<double> l(n);
    double top = -std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < n; ++j) {
      l[j] = std::log(c[j]) + (std::isfinite(d[j].log_likelihood)
                                   ? d[j].log_likelihood
                                   : -std::numeric_limits<double>::infinity());
      top = std::max(top, l[j]);
    }
    double sum = 0;
    for (size_t j = 0; j < n; ++j) sum += mu_[j] = std::exp(l[j] - top);
    for (double& m : mu_) m = std::max(kMinProbability, m / sum);
    sum = 0;
    for (double m : mu_) sum += m;
    for (double& m : mu_) m /= sum;
  }
  Combine();
  ++used_;
  FixDecision out = d[most_likely(true)];
  out.reason.clear();
  return out;
}

FixDecision MultipleModelFilter::Reset(const FixReading& fix) {
  FixDecision d;
  for (InsErrorFilter& m : members_) d = m.Reset(fix);
  if (d.used) {
    mu_ = prior_;
    mixed_at_s_ = time_s();
    ++used_;
  } else {
    ++refused_;
  }
  Combine();
  return d;
}

Eigen::Matrix3d MultipleModelFilter::mixture_position_cov_ned() const {
  if (members_.size() == 1 || !combined_.started()) return combined_.position_cov_ned();
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  const common::Geodetic x = combined_.position();
  for (size_t i = 0; i < members_.size(); ++i) {
    const Eigen::Vector3d d = common::LocalNed(x).ToNed(members_[i].position());
    P += mu_[i] * (members_[i].position_cov_ned() + d * d.transpose());
  }
  return 0.5 * (P + P.transpose());
}

Eigen::Matrix3d MultipleModelFilter::position_cov_ned_learned(double shared_map_sigma_m) const {
  if (members_.size() == 1 || !combined_.started()) return combined_.position_cov_ned();
  // The mixture's own covariance, the good map's member (the first) with the learned offset
  // beside it: that member has no offset of its own, and the map-off member carries its own.
  const double v = shared_map_sigma_m * shared_map_sigma_m;
  Eigen::Matrix3d P = mixture_position_cov_ned();
  P(0, 0) += mu_.front() * v;
  P(1, 1) += mu_.front() * v;
  return P;
}

void MultipleModelFilter::Combine() {
  combined_ = members_.front();
  if (members_.size() == 1 || !combined_.started()) return;
  State x = State::Zero();
  for (size_t i = 0; i < members_.size(); ++i) x += mu_[i] * members_[i].state();
  // The covariance: the map-off member's, about the mixture's mean. The fixes tell the
  // hypotheses apart by how the map's error varies along the track, never by an offset the
  // map shares with every fix (each hypothesis explains that one, the good map's as the INS's
  // own error), so no run of fixes proves the map good: the sigma keeps what the map may be
  // off by, and the mean follows the likelier hypothesis.
  const State d = members_.back().state() - x;
  const Covariance P = members_.back().covariance() + d * d.transpose();
  combined_.SetState(x, 0.5 * (P + P.transpose()));
}

}  // namespace navmark::client::fusion
