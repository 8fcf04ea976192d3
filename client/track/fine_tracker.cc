#include "client/track/fine_tracker.h"

#include <algorithm>
#include <cmath>

#include "client/match/guided_matcher.h"
#include "client/track/local_frame.h"
#include "client/track/solve_fix.h"
#include "common/stopwatch.h"

namespace navmark::client::track {
namespace {

// The guided matching radius: the prior's position and attitude uncertainty, seen from the
// camera at the landmarks' depth.
double SearchRadiusPx(const PosePrior& prior, const common::PinholeIntrinsics& k, double depth,
                      const TrackerOptions& o) {
  const double f = std::sqrt(k.fx * k.fy);
  const double sigma_h = std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  return std::clamp(
      o.search_sigmas * std::hypot(sigma_h * f / depth, prior.attitude_sigma_rad * f) + 2,
      o.min_radius_px, double(std::max(k.width, k.height)));
}

// The matches as the estimators take them, with each landmark's position uncertainty and the
// keypoint's (coarser scales are located less precisely).
void Correspondences(const match::ImageKeypoints& kp, const match::Landmarks& lm,
                     const std::vector<match::GuidedMatch>& matches, const Projection& proj,
                     const common::PinholeIntrinsics& k, const TrackerOptions& o,
                     std::vector<pose::Correspondence>* corr, std::vector<int32_t>* corr_landmark) {
  for (const match::GuidedMatch& m : matches) {
    const int32_t j = m.landmark;
    pose::Correspondence c;
    c.pixel = kp.pixel[m.keypoint];
    c.ray = k.Ray(c.pixel);
    c.world = proj.local[j];
    const double sh = lm.sigma_h_m[j], sv = lm.sigma_v_m[j];
    pose::SetLandmarkUncertainty(sh, sv, o.landmark_relief_sigma_m, &c);
    c.pixel_sigma = o.pixel_sigma * std::clamp(std::sqrt(kp.size_px[m.keypoint] / 12.0), 1.0, 4.0);
    corr->push_back(c);
    corr_landmark->push_back(j);
  }
}

}  // namespace

TrackResult TrackFrame(const match::ImageKeypoints& kp, const match::Landmarks& lm,
                       const common::PinholeIntrinsics& k, const common::CameraMount& mount,
                       const PosePrior& prior, const TrackerOptions& o) {
  TrackResult out;
  const common::Stopwatch t_match;
  if (kp.size() == 0 || lm.size() == 0) {
    out.reason = kp.size() == 0 ? "no keypoints in the frame" : "no landmarks for this area";
    return out;
  }
  if (kp.descriptor_bytes != lm.descriptor_bytes) {
    out.reason = "keypoint and landmark descriptors differ in size";
    return out;
  }
  const LocalFrame frame = LocalFrameAtPrior(prior, mount);
  Projection proj;
  if (!ProjectQueried(lm, k, frame, &proj, &out)) return out;
  out.search_radius_px = SearchRadiusPx(prior, k, proj.mean_depth, o);

  match::GuidedMatchOptions mo;
  mo.radius_px = out.search_radius_px;
  mo.ratio = o.ratio;
  mo.max_hamming = o.max_hamming;
  mo.width = k.width;
  mo.height = k.height;
  std::vector<pose::Correspondence> corr;
  std::vector<int32_t> corr_landmark;
  Correspondences(kp, lm, match::MatchAroundProjections(kp, lm, proj.visible, proj.pixel, mo), proj,
                  k, o, &corr, &corr_landmark);
  out.match_ms = t_match.Ms();
  std::vector<int64_t> ids;
  for (int32_t j : corr_landmark) ids.push_back(lm.id[j]);
  SolveFix(corr, ids, frame, proj.mean_depth, k, mount, prior, o, &out);
  return out;
}

}  // namespace navmark::client::track
