#include "client/track/landmark_residuals.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::client::track {

void LandmarkResiduals::Totals::Add(const Sum& s, double sign) {
  if (s.n < 1) return;
  within += sign * std::max(0.0, s.squares - s.ecef.squaredNorm() / s.n);
  dof += sign * (s.n - 1);
  if (s.n < 2) return;
  mean2 += sign * s.ecef.squaredNorm() / (double(s.n) * s.n);
  inv_n += sign / s.n;
  repeated += sign;
}

double LandmarkResiduals::sighting_variance() const {
  if (totals_.repeated < min_repeated_ || totals_.dof < 1) return 0;
  return totals_.within / (2 * totals_.dof);  // two horizontal axes
}

double LandmarkResiduals::landmark_variance() const {
  if (totals_.repeated < min_repeated_) return 0;
  // E |mean_j|^2 = 2 (tau^2 + sigma^2 / n_j) over the two axes.
  const double s2 = sighting_variance();
  return std::max(0.0, (totals_.mean2 - 2 * s2 * totals_.inv_n) / (2 * totals_.repeated));
}

void LandmarkResiduals::Apply(match::Landmarks* lm) {
  ++frame_;
  applied_.clear();
  // Each landmark's mean residual, shrunk to its posterior mean under the spread the flight's
  // landmarks show (n tau^2 / (n tau^2 + sigma^2)): within the flight's own year nothing
  // repeats and nothing moves; across years most of it does.
  const double tau2 = landmark_variance(), s2 = sighting_variance();
  if (!(tau2 > 0)) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<std::pair<size_t, Eigen::Vector3d>> moves;
  for (size_t i = 0; i < lm->size(); ++i) {
    auto it = sum_.find(lm->id[i]);
    if (it == sum_.end()) continue;
    const double n = it->second.n;
    const Eigen::Vector3d d = it->second.ecef / n * (n * tau2 / (n * tau2 + s2));
    moves.emplace_back(i, d);
    mean += d;
  }
  if (moves.empty()) return;
  mean /= double(moves.size());
  for (const auto& [i, d] : moves) {
    lm->ecef[i] += d - mean;
    applied_[lm->id[i]] = d - mean;
  }
}

void LandmarkResiduals::Learn(const TrackResult& t, const common::PinholeIntrinsics& k,
                              const common::CameraMount& mount) {
  if (!t.fix) return;
  const common::CameraPose pose = common::CameraPoseFromBody(t.body, t.attitude, mount);
  const size_t m = std::min({t.inlier_ids.size(), t.inlier_pixels.size(), t.inlier_ecef.size()});
  for (size_t j = 0; j < m; ++j) {
    // The inlier's ray from the fixed pose onto the horizontal plane through its landmark.
    const Eigen::Vector3d& L = t.inlier_ecef[j];
    const Eigen::Vector3d up = -common::EcefToNedAt(common::EcefToGeodetic(L)).row(2).transpose();
    const Eigen::Vector3d ray = pose.R_cam_ecef * k.Ray(t.inlier_pixels[j]);
    const double den = up.dot(ray);
    if (!(std::abs(den) > 1e-6)) continue;
    const double s = up.dot(L - pose.center_ecef) / den;
    if (!(s > 0)) continue;
    Eigen::Vector3d r = pose.center_ecef + s * ray - L;
    r -= up * up.dot(r);
    auto a = applied_.find(t.inlier_ids[j]);
    if (a != applied_.end()) r += a->second;  // against the stored place
    if (!r.allFinite()) continue;
    Sum& sum = sum_[t.inlier_ids[j]];
    totals_.Add(sum, -1);
    sum.ecef += r;
    sum.squares += r.squaredNorm();
    ++sum.n;
    sum.last_frame = frame_;
    totals_.Add(sum, +1);
  }
  if (sum_.size() > max_landmarks_) Forget();
}

void LandmarkResiduals::Forget() {
  std::vector<int64_t> last;
  last.reserve(sum_.size());
  for (const auto& [id, s] : sum_) last.push_back(s.last_frame);
  // Keep the newest half of the bound, so that forgetting happens once in many frames.
  const size_t drop = sum_.size() - max_landmarks_ / 2;
  std::nth_element(last.begin(), last.begin() + drop, last.end());
  const int64_t keep_from = last[drop];
  std::erase_if(sum_, [&](const auto& e) {
    if (e.second.last_frame >= keep_from) return false;
    totals_.Add(e.second, -1);
    return true;
  });
}

}  // namespace navmark::client::track
