#include "client/pose/template_tracker.h"

#include <algorithm>
#include <cmath>

#include "client/match/ground_rectification.h"
#include "client/match/template_matcher.h"
#include "client/pose/local_frame.h"
#include "client/pose/solve_fix.h"
#include "common/stopwatch.h"
#include "features/template_patch.h"

namespace navmark::client::pose {
namespace {

constexpr int kPatchBytes = features::kTemplateSide * features::kTemplateSide;

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

TrackResult TrackFrameByTemplates(const cv::Mat& grey, const match::Landmarks& lm,
                                  const common::PinholeIntrinsics& k,
                                  const common::CameraMount& mount, const PosePrior& prior,
                                  const TrackerOptions& o, const TemplateTrackerOptions& to,
                                  match::TemplateChannelCache* cache) {
  TrackResult out;
  const common::Stopwatch t_match;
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
  const LocalFrame frame = LocalFrameAtPrior(prior, mount);
  Projection proj;
  if (!ProjectQueried(lm, k, frame, &proj, &out)) return out;
  // The grid takes the templates' pixel size (the most common one, should the cache hold
  // several) and the plane of their median height.
  std::vector<double> gsds, downs;
  for (int32_t j : proj.visible) {
    gsds.push_back(lm.abs_scale_m[size_t(j)] / features::kTemplateSide);
    downs.push_back(proj.local[size_t(j)].z());
  }
  const double gsd = Median(gsds);
  match::FrameGeometry geo{k, frame.prior_pose.R_world_cam, frame.prior_pose.center};
  match::RectificationOptions ro;
  ro.gsd_m = gsd;
  ro.max_off_nadir_deg = to.max_off_nadir_deg;
  auto rect = match::GroundRectification::Plan(geo, Median(downs), ro);
  if (!rect.ok()) {
    out.reason = rect.status().message();
    return out;
  }
  const cv::Rect whole(cv::Point(0, 0), rect->size());

  // Where the prior puts each template on the grid.
  std::vector<Eigen::Vector2d> predicted;
  std::vector<int32_t> landmark_of;  // index into lm of each template
  for (size_t i = 0; i < proj.visible.size(); ++i) {
    if (std::abs(gsds[i] / gsd - 1) > 0.01) continue;
    const auto uv = rect->PixelToGrid(proj.pixel[i]);
    if (!uv || !whole.contains(cv::Point(int(uv->x()), int(uv->y())))) continue;
    predicted.push_back(*uv);
    landmark_of.push_back(proj.visible[i]);
  }
  if (predicted.empty()) {
    out.reason = "no template of the cache lies on the ground the frame sees";
    return out;
  }
  if (int(predicted.size()) > to.max_templates) {
    // Evenly over the ground they cover: the first template of each cell of a grid with about
    // max_templates cells.
    cv::Rect2d box(predicted[0].x(), predicted[0].y(), 1, 1);
    for (const auto& p : predicted) box |= cv::Rect2d(p.x(), p.y(), 1, 1);
    const double cell = std::max(1.0, std::sqrt(box.area() / to.max_templates));
    const int cols = int(box.width / cell) + 1, rows = int(box.height / cell) + 1;
    std::vector<bool> taken(size_t(cols) * size_t(rows), false);
    size_t kept = 0;
    for (size_t i = 0; i < predicted.size(); ++i) {
      const int cx = std::clamp(int((predicted[i].x() - box.x) / cell), 0, cols - 1);
      const int cy = std::clamp(int((predicted[i].y() - box.y) / cell), 0, rows - 1);
      if (taken[size_t(cy * cols + cx)]) continue;
      taken[size_t(cy * cols + cx)] = true;
      predicted[kept] = predicted[i];
      landmark_of[kept] = landmark_of[i];
      ++kept;
    }
    predicted.resize(kept);
    landmark_of.resize(kept);
  }
  match::TemplateChannelCache frame_only;
  if (!cache) cache = &frame_only;
  cache->NextFrame();
  std::vector<const match::TemplateChannels*> templates;
  for (int32_t j : landmark_of) {
    templates.push_back(&cache->Get(lm.id[size_t(j)],
                                    lm.descriptors.data() + size_t(j) * kPatchBytes, to.channels));
  }
  // The window the prior allows: its position and attitude uncertainty on the ground.
  const double sigma_h = std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  const double reach_m =
      o.search_sigmas * std::hypot(sigma_h, prior.attitude_sigma_rad * proj.mean_depth);
  match::TemplateMatchOptions mo;
  mo.radius_px = std::clamp(int(std::ceil(reach_m / gsd)) + 2, 4, to.max_radius_px);
  mo.fine_radius_px = to.fine_radius_px;
  mo.min_score = to.min_score;
  out.search_radius_px = mo.radius_px * gsd / rect->frame_gsd_m();

  // Only the ground the templates can be found on is resampled and described.
  const int margin = features::kTemplateSide / 2 + mo.radius_px + mo.fine_radius_px + 8;
  cv::Rect roi(cv::Point(int(predicted[0].x()), int(predicted[0].y())), cv::Size(1, 1));
  for (const auto& p : predicted) roi |= cv::Rect(int(p.x()), int(p.y()), 1, 1);
  roi = cv::Rect(roi.x - margin, roi.y - margin, roi.width + 2 * margin, roi.height + 2 * margin) &
        whole;
  if (auto s = rect->Resample(grey, roi); !s.ok()) {
    out.reason = s.message();
    return out;
  }
  roi = rect->roi();
  // The channels' memory is kept from frame to frame (megabytes; see OrientedGradients).
  thread_local std::vector<float> channel_memory;
  const size_t need = size_t(roi.area()) * features::kGradientChannels;
  if (channel_memory.size() < need) channel_memory.resize(need);
  cv::Mat channels(roi.size(), CV_32FC(features::kGradientChannels), channel_memory.data());
  features::ChannelImage(to.channels, rect->image(), rect->valid(), 2.0, &channels);
  const Eigen::Vector2d origin(roi.x, roi.y);
  for (auto& p : predicted) p -= origin;
  match::TemplateMatchResult matched =
      match::MatchTemplates(channels, rect->valid(), templates, predicted, mo);
  for (auto& m : matched.matches) m.grid += origin;

  // Each match back into the frame: the pixel that sees the ground where it was found.
  const double pixel_sigma = std::max(0.3, to.match_sigma * gsd / rect->frame_gsd_m());
  std::vector<Correspondence> corr;
  std::vector<int64_t> ids;
  for (const match::TemplateMatch& m : matched.matches) {
    const auto px = rect->GridToPixel(m.grid);
    if (!px) continue;
    const int32_t j = landmark_of[size_t(m.index)];
    Correspondence c;
    c.pixel = *px;
    c.ray = k.Ray(c.pixel);
    c.world = proj.local[size_t(j)];
    const double sh = lm.sigma_h_m[size_t(j)], sv = lm.sigma_v_m[size_t(j)];
    SetLandmarkUncertainty(sh, sv, o.landmark_relief_sigma_m, &c);
    c.pixel_sigma = pixel_sigma;
    corr.push_back(c);
    ids.push_back(lm.id[size_t(j)]);
  }
  out.match_ms = t_match.Ms();
  SolveFix(corr, ids, frame, proj.mean_depth, k, mount, prior, o, &out);
  return out;
}

}  // namespace navmark::client::pose
