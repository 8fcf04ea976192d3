#include "client/track/template_tracker.h"

#include <algorithm>
#include <cmath>

#include "client/match/ground_rectification.h"
#include "client/match/template_matcher.h"
#include "client/track/local_frame.h"
#include "client/track/solve_fix.h"
#include "common/stopwatch.h"
#include "features/template_patch.h"

namespace navmark::client::track {
namespace {

constexpr int kPatchBytes = features::kTemplateSide * features::kTemplateSide;

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The templates a frame matches: where the prior puts each one on the grid, and which landmark
// it is.
struct Placed {
  std::vector<Eigen::Vector2d> grid;
  std::vector<int32_t> landmark;  // index into the landmarks
};

// The visible templates of the grid's pixel size whose predicted place lies on the grid.
Placed PlaceTemplates(const Projection& proj, const std::vector<double>& gsds, double gsd,
                      const match::GroundRectification& rect) {
  const cv::Rect whole(cv::Point(0, 0), rect.size());
  Placed out;
  for (size_t i = 0; i < proj.visible.size(); ++i) {
    if (std::abs(gsds[i] / gsd - 1) > 0.01) continue;
    const auto uv = rect.PixelToGrid(proj.pixel[i]);
    if (!uv || !whole.contains(cv::Point(int(uv->x()), int(uv->y())))) continue;
    out.grid.push_back(*uv);
    out.landmark.push_back(proj.visible[i]);
  }
  return out;
}

// At most `max` of them, evenly over the ground they cover: the first template of each cell of
// a grid with about `max` cells.
void SpreadEvenly(int max, Placed* placed) {
  std::vector<Eigen::Vector2d>& predicted = placed->grid;
  if (int(predicted.size()) <= max) return;
  cv::Rect2d box(predicted[0].x(), predicted[0].y(), 1, 1);
  for (const auto& p : predicted) box |= cv::Rect2d(p.x(), p.y(), 1, 1);
  const double cell = std::max(1.0, std::sqrt(box.area() / max));
  const int cols = int(box.width / cell) + 1, rows = int(box.height / cell) + 1;
  std::vector<bool> taken(size_t(cols) * size_t(rows), false);
  size_t kept = 0;
  for (size_t i = 0; i < predicted.size(); ++i) {
    const int cx = std::clamp(int((predicted[i].x() - box.x) / cell), 0, cols - 1);
    const int cy = std::clamp(int((predicted[i].y() - box.y) / cell), 0, rows - 1);
    if (taken[size_t(cy * cols + cx)]) continue;
    taken[size_t(cy * cols + cx)] = true;
    predicted[kept] = predicted[i];
    placed->landmark[kept] = placed->landmark[i];
    ++kept;
  }
  predicted.resize(kept);
  placed->landmark.resize(kept);
}

// Resamples only the ground the templates can be found on, describes it in the templates'
// channels and matches them there; the matches' places are on the whole grid. The reason when
// the frame cannot be resampled.
common::StatusOr<match::TemplateMatchResult> ResampleAndMatch(
    const cv::Mat& grey, const Placed& placed,
    const std::vector<const match::TemplateChannels*>& templates,
    const match::TemplateMatchOptions& mo, features::ChannelKind channel_kind,
    match::GroundRectification* rect) {
  const cv::Rect whole(cv::Point(0, 0), rect->size());
  const std::vector<Eigen::Vector2d>& predicted = placed.grid;
  const int margin = features::kTemplateSide / 2 + mo.radius_px + mo.fine_radius_px + 8;
  cv::Rect roi(cv::Point(int(predicted[0].x()), int(predicted[0].y())), cv::Size(1, 1));
  for (const auto& p : predicted) roi |= cv::Rect(int(p.x()), int(p.y()), 1, 1);
  roi = cv::Rect(roi.x - margin, roi.y - margin, roi.width + 2 * margin, roi.height + 2 * margin) &
        whole;
  NAVMARK_RETURN_IF_ERROR(rect->Resample(grey, roi));
  roi = rect->roi();
  // The channels' memory is kept from frame to frame (megabytes; see OrientedGradients).
  thread_local std::vector<float> channel_memory;
  const size_t need = size_t(roi.area()) * features::kGradientChannels;
  if (channel_memory.size() < need) channel_memory.resize(need);
  cv::Mat channels(roi.size(), CV_32FC(features::kGradientChannels), channel_memory.data());
  // Its support too: where the channels are the frame's, which the correlation keeps to.
  thread_local cv::Mat support;
  features::ChannelImage(channel_kind, rect->image(), rect->valid(), 2.0, &channels, &support);
  const Eigen::Vector2d origin(roi.x, roi.y);
  std::vector<Eigen::Vector2d> in_roi = predicted;
  for (auto& p : in_roi) p -= origin;
  match::TemplateMatchResult matched =
      match::MatchTemplates(channels, support, templates, in_roi, mo);
  for (auto& m : matched.matches) m.grid += origin;
  return matched;
}

// Each match back into the frame: the pixel that sees the ground where it was found, with the
// landmark it is and their uncertainties.
void ToCorrespondences(const match::TemplateMatchResult& matched, const Placed& placed,
                       const Projection& proj, const match::Landmarks& lm,
                       const match::GroundRectification& rect, const common::PinholeIntrinsics& k,
                       double pixel_sigma, double relief_sigma_m,
                       std::vector<pose::Correspondence>* corr, std::vector<int64_t>* ids) {
  for (const match::TemplateMatch& m : matched.matches) {
    const auto px = rect.GridToPixel(m.grid);
    if (!px) continue;
    const int32_t j = placed.landmark[size_t(m.index)];
    pose::Correspondence c;
    c.pixel = *px;
    c.ray = k.Ray(c.pixel);
    c.world = proj.local[size_t(j)];
    const double sh = lm.sigma_h_m[size_t(j)], sv = lm.sigma_v_m[size_t(j)];
    pose::SetLandmarkUncertainty(sh, sv, relief_sigma_m, &c);
    c.pixel_sigma = pixel_sigma;
    corr->push_back(c);
    ids->push_back(lm.id[size_t(j)]);
  }
}

// A pass's correspondences, with their landmarks and the mean depth of what the frame sees.
struct Matched {
  std::vector<pose::Correspondence> corr;
  std::vector<int64_t> ids;
  double mean_depth = 0;
};

// The templates placed where `geometry` (a camera pose in `frame`) puts them, the frame
// rectified for it, and each searched within 3 sigma of `sigma_h_m` and `attitude_sigma_rad`
// on the ground; the correspondences in `frame`. False with out->reason when there are none
// to solve with.
bool MatchAt(const cv::Mat& grey, const match::Landmarks& lm, const common::PinholeIntrinsics& k,
             const LocalFrame& frame, const pose::Pose& geometry, double sigma_h_m,
             double attitude_sigma_rad, const TrackerOptions& o, const TemplateTrackerOptions& to,
             match::TemplateChannelCache* cache, Matched* matched_out, TrackResult* out) {
  const common::Stopwatch t_match;
  LocalFrame at = frame;
  at.prior_pose = geometry;
  Projection proj;
  if (!ProjectQueried(lm, k, at, &proj, out)) return false;
  // The grid takes the templates' pixel size (the most common one, should the cache hold
  // several) and the plane of their median height.
  std::vector<double> gsds, downs;
  for (int32_t j : proj.visible) {
    gsds.push_back(lm.abs_scale_m[size_t(j)] / features::kTemplateSide);
    downs.push_back(proj.local[size_t(j)].z());
  }
  const double gsd = Median(gsds);
  match::FrameGeometry geo{k, geometry.R_world_cam, geometry.center};
  match::RectificationOptions ro;
  ro.gsd_m = gsd;
  ro.max_off_nadir_deg = to.max_off_nadir_deg;
  auto rect = match::GroundRectification::Plan(geo, Median(downs), ro);
  if (!rect.ok()) {
    out->reason = rect.status().message();
    return false;
  }
  // Where the pose puts each template on the grid; at most max_templates of them.
  Placed placed = PlaceTemplates(proj, gsds, gsd, *rect);
  if (placed.grid.empty()) {
    out->reason = "no template of the cache lies on the ground the frame sees";
    return false;
  }
  SpreadEvenly(to.max_templates, &placed);
  std::vector<const match::TemplateChannels*> templates;
  for (int32_t j : placed.landmark) {
    templates.push_back(&cache->Get(lm.id[size_t(j)],
                                    lm.descriptors.data() + size_t(j) * kPatchBytes, to.channels));
  }
  // The window the pose's uncertainty allows on the ground.
  const double reach_m =
      o.search_sigmas * std::hypot(sigma_h_m, attitude_sigma_rad * proj.mean_depth);
  match::TemplateMatchOptions mo;
  mo.radius_px = std::clamp(int(std::ceil(reach_m / gsd)) + 2, 4, to.max_radius_px);
  mo.fine_radius_px = to.fine_radius_px;
  mo.min_score = to.min_score;
  out->search_radius_px = mo.radius_px * gsd / rect->frame_gsd_m();
  auto matched = ResampleAndMatch(grey, placed, templates, mo, to.channels, &*rect);
  if (!matched.ok()) {
    out->reason = matched.status().message();
    return false;
  }
  ToCorrespondences(*matched, placed, proj, lm, *rect, k,
                    std::max(0.3, to.match_sigma * gsd / rect->frame_gsd_m()),
                    o.landmark_relief_sigma_m, &matched_out->corr, &matched_out->ids);
  matched_out->mean_depth = proj.mean_depth;
  out->match_ms = t_match.Ms();
  return true;
}

}  // namespace

double TemplateNoiseFloor(const TemplateTrackerOptions& t, double keypoint_floor,
                          std::optional<double> spread_m) {
  if (!spread_m || !std::isfinite(*spread_m) || !(t.floor_spread_m > 0)) return keypoint_floor;
  const double share = std::clamp(*spread_m / t.floor_spread_m, 0.0, 1.0);
  return t.min_noise_scale + (keypoint_floor - t.min_noise_scale) * share;
}

TrackResult TrackFrameByTemplates(const cv::Mat& grey, const match::Landmarks& lm,
                                  const common::PinholeIntrinsics& k,
                                  const common::CameraMount& mount, const PosePrior& prior,
                                  const TrackerOptions& o, const TemplateTrackerOptions& to,
                                  match::TemplateChannelCache* cache) {
  TrackResult out;
  if (grey.empty()) {
    out.reason = "no frame image";
    return out;
  }
  if (lm.size() == 0) {
    out.reason = "no landmarks for this area";
    return out;
  }
  if (lm.descriptor_bytes != kPatchBytes) {
    out.reason = "the landmarks are not templates";
    return out;
  }
  match::TemplateChannelCache frame_only;
  if (!cache) cache = &frame_only;
  cache->NextFrame();
  const LocalFrame frame = LocalFrameAtPrior(prior, mount);
  TrackerOptions solve = o;
  solve.min_noise_scale = to.min_noise_scale;
  const double sigma_h = std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  Matched first;
  if (!MatchAt(grey, lm, k, frame, frame.prior_pose, sigma_h, prior.attitude_sigma_rad, o, to,
               cache, &first, &out)) {
    return out;
  }
  SolveFix(first.corr, first.ids, frame, first.mean_depth, k, mount, prior, solve, &out);
  if (!WorthMatchingAgain(prior, out, o)) return out;
  // The frame rectified again with the pose the image found, and matched inside that pose's
  // uncertainty (the grid's perspective was the INS attitude's); solved against the INS
  // prior still. Once: a third pass measured worse (the frames whose attitude still moves are
  // those the image cannot settle).
  const PosePrior at = PriorAtFix(out);
  TrackResult again;
  Matched second;
  if (!MatchAt(grey, lm, k, frame, CameraPoseInFrame(frame, at.body, at.attitude, mount),
               std::sqrt(std::max(at.cov_ned(0, 0), at.cov_ned(1, 1))), at.attitude_sigma_rad, o,
               to, cache, &second, &again)) {
    return out;
  }
  SolveFix(second.corr, second.ids, frame, second.mean_depth, k, mount, prior, solve, &again);
  TakeSecondPass(std::move(again), &out);
  return out;
}

}  // namespace navmark::client::track
