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

// A pass's correspondences, with their landmarks and the mean depth of what the frame sees.
struct Matched {
  std::vector<pose::Correspondence> corr;
  std::vector<int64_t> ids;
  double mean_depth = 0;
};

// The landmarks projected with `frame`'s prior pose (in its coordinates) and matched within
// `window`'s uncertainty around their projections. False with out->reason when none is seen.
bool MatchAt(const match::ImageKeypoints& kp, const match::Landmarks& lm,
             const common::PinholeIntrinsics& k, const LocalFrame& frame, const PosePrior& window,
             const TrackerOptions& o, Matched* matched, TrackResult* out) {
  Projection proj;
  if (!ProjectQueried(lm, k, frame, &proj, out)) return false;
  out->search_radius_px = SearchRadiusPx(window, k, proj.mean_depth, o);
  match::GuidedMatchOptions mo;
  mo.radius_px = out->search_radius_px;
  mo.ratio = o.ratio;
  mo.max_hamming = o.max_hamming;
  mo.width = k.width;
  mo.height = k.height;
  std::vector<int32_t> corr_landmark;
  Correspondences(kp, lm, match::MatchAroundProjections(kp, lm, proj.visible, proj.pixel, mo), proj,
                  k, o, &matched->corr, &corr_landmark);
  for (int32_t j : corr_landmark) matched->ids.push_back(lm.id[j]);
  matched->mean_depth = proj.mean_depth;
  return true;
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
  Matched first;
  if (!MatchAt(kp, lm, k, frame, prior, o, &first, &out)) return out;
  out.match_ms = t_match.Ms();
  SolveFix(first.corr, first.ids, frame, first.mean_depth, k, mount, prior, o, &out);
  if (!WorthMatchingAgain(prior, out, o)) return out;
  // Matched again where the fix puts the landmarks, inside its own uncertainty, and solved
  // against the INS prior still: the prior's window, 3 sigma of an attitude degrees off, held
  // many landmarks per keypoint and the ratio test refused the right ones among them.
  const common::Stopwatch t_again;
  const PosePrior at = PriorAtFix(out);
  LocalFrame at_frame = frame;
  at_frame.prior_pose = CameraPoseInFrame(frame, at.body, at.attitude, mount);
  TrackResult again;
  Matched second;
  if (!MatchAt(kp, lm, k, at_frame, at, o, &second, &again)) return out;
  again.match_ms = t_again.Ms();
  SolveFix(second.corr, second.ids, frame, second.mean_depth, k, mount, prior, o, &again);
  TakeSecondPass(std::move(again), &out);
  return out;
}

}  // namespace navmark::client::track
