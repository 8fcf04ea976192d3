#include "client/track/onboard_locator.h"

#include <algorithm>
#include <cmath>

#include "client/cache/landmark_columns.h"
#include "client/match/keypoints.h"
#include "client/match/scale_filter.h"
#include "client/track/template_tracker.h"
#include "client/track/terrain.h"
#include "common/camera_footprint.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"
#include "common/stopwatch.h"

namespace navmark::client::track {

OnboardLocator::OnboardLocator(cache::TileCache* cache, common::PinholeIntrinsics camera,
                               common::CameraMount mount, LocatorOptions options)
    : tiles_(cache, options.query), camera_(camera), mount_(mount), o_(std::move(options)) {}

double OnboardLocator::FootprintReach(double agl, const PosePrior& prior) const {
  const double half_diag =
      std::hypot(camera_.width, camera_.height) / 2 / std::sqrt(camera_.fx * camera_.fy);
  const Eigen::Vector3d axis_body = mount_.R_cam_body * Eigen::Vector3d::UnitZ();
  const double off_nadir = std::acos(std::clamp(axis_body.z(), -1.0, 1.0));
  return agl * std::tan(std::min(1.3, off_nadir + std::atan(half_diag))) +
         3 * std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
}

common::StatusOr<match::Landmarks> OnboardLocator::GatherLandmarks(
    const common::TileId& nw, const common::TileId& se, bool scale_filter,
    const match::ScaleWindow& window, LocateResult* out, double* db_min_scale) {
  struct Ref {
    const v1::LandmarkColumns* cols;
    int i;
    uint8_t rank;
  };
  std::vector<Ref> refs;
  for (uint32_t x = nw.x; x <= se.x; ++x) {
    for (uint32_t y = nw.y; y <= se.y; ++y) {
      NAVMARK_ASSIGN_OR_RETURN(const v1::LandmarkColumns* c, tiles_.Tile({o_.zoom, x, y}));
      if (!c) {
        ++out->tiles_missing;
        continue;
      }
      ++out->tiles;
      for (int i = 0; i < c->id_size(); ++i) {
        const double s = c->abs_scale_m(i);
        if (scale_filter && (s < window.min_m || s > window.max_m)) continue;
        refs.push_back({c, i, uint8_t(c->navrank()[i])});
        *db_min_scale = std::min(*db_min_scale, s);
      }
    }
  }
  if (int(refs.size()) > o_.max_landmarks) {
    std::partial_sort(refs.begin(), refs.begin() + o_.max_landmarks, refs.end(),
                      [](const Ref& a, const Ref& b) { return a.rank > b.rank; });
    refs.resize(o_.max_landmarks);
  }
  match::Landmarks lm;
  v1::LandmarkColumns merged;
  for (const Ref& r : refs) cache::AppendLandmarkRow(*r.cols, r.i, &merged);
  NAVMARK_RETURN_IF_ERROR(lm.Append(merged));
  return lm;
}

common::StatusOr<LocateResult> OnboardLocator::Locate(const features::FrameFeatures& features,
                                                      const PosePrior& prior) {
  LocateResult out;
  const common::Stopwatch load_clock;
  tiles_.BoundMemory();
  const double lat = common::RadToDeg(prior.body.lat), lon = common::RadToDeg(prior.body.lon);
  NAVMARK_ASSIGN_OR_RETURN(const common::TileId nadir, common::TileForLonLat(lon, lat, o_.zoom));
  NAVMARK_ASSIGN_OR_RETURN(const std::optional<double> terrain, TerrainUnder(tiles_, nadir));
  if (!terrain) {
    LocateResult r;
    r.track.reason = "no cached landmarks under the aircraft (tile " + common::ToString(nadir) +
                     " and the 3 rings of tiles around it): preload this area";
    r.tiles_missing = 1;
    return r;
  }
  out.terrain_m = *terrain;
  const double agl = prior.body.height - *terrain;
  if (!(agl > 1)) {
    LocateResult r;
    r.track.reason = "the INS height is below the landmarks' terrain";
    return r;
  }
  const double reach = FootprintReach(agl, prior);
  const double dlat = reach / common::kMetresPerDegree,
               dlon = reach / (common::kMetresPerDegree * std::cos(prior.body.lat));
  NAVMARK_ASSIGN_OR_RETURN(auto nw, common::TileForLonLat(lon - dlon, lat + dlat, o_.zoom));
  NAVMARK_ASSIGN_OR_RETURN(auto se, common::TileForLonLat(lon + dlon, lat - dlat, o_.zoom));
  // Scale window the camera can resolve at this height (§5.5.5).
  const bool templates = o_.query.kind() == v1::DESCRIPTOR_KIND_TEMPLATE;
  // Templates are not filtered by scale: the tracker rectifies the frame to their pixel size.
  const bool scale_filter = o_.scale_filter && !templates;
  match::ScaleWindow window{0, 0};
  if (scale_filter) {
    NAVMARK_ASSIGN_OR_RETURN(window,
                             match::ResolvableLandmarkScales(camera_, agl, o_.min_keypoint_px));
  }
  double db_min_scale = 1e300;
  NAVMARK_ASSIGN_OR_RETURN(match::Landmarks lm,
                           GatherLandmarks(nw, se, scale_filter, window, &out, &db_min_scale));
  if (o_.learn_residuals) residuals_.Apply(&lm);
  const TrackerOptions tracker = TrackerForThisFrame();
  out.landmarks = int(lm.size());
  out.load_ms = load_clock.Ms();
  if (templates) {
    out.extract_ms = features.extract_ms;
    TemplateTrackerOptions to = o_.templates;
    to.min_noise_scale =
        TemplateNoiseFloor(o_.templates, tracker.min_noise_scale, learned_spread());
    out.track = track::TrackFrameByTemplates(features.grey, lm, camera_, mount_, prior, tracker, to,
                                             &template_channels_);
    if (o_.learn_residuals) residuals_.Learn(out.track, camera_, mount_);
    return out;
  }

  // Keypoints: the j strongest not finer than the database.
  const std::vector<cv::KeyPoint>& kps = features.keypoints;
  const cv::Mat& desc = features.descriptors;
  std::vector<bool> keep;
  if (o_.scale_filter && lm.size() > 0) {
    std::vector<float> sizes;
    for (const auto& k : kps) sizes.push_back(k.size);
    NAVMARK_ASSIGN_OR_RETURN(const double gsd, common::NadirGsd(camera_, agl));
    keep = match::KeypointsNotFinerThanDatabase(sizes, gsd, db_min_scale);
  }
  const match::ImageKeypoints ik = match::StrongestKeypoints(kps, desc, size_t(o_.max_keypoints),
                                                             keep.empty() ? nullptr : &keep);
  out.keypoints = int(ik.size());
  out.extract_ms = features.extract_ms;
  out.track = track::TrackFrame(ik, lm, camera_, mount_, prior, tracker);
  if (o_.learn_residuals) residuals_.Learn(out.track, camera_, mount_);
  return out;
}

std::optional<double> OnboardLocator::learned_spread() const {
  const double tau2 = residuals_.landmark_variance();
  if (!o_.learn_residuals || !(tau2 > 0)) return std::nullopt;
  return std::sqrt(tau2);
}

std::optional<double> OnboardLocator::learned_map_sigma() const {
  const auto spread = learned_spread();
  if (!spread || !(o_.map_sigma_per_spread > 0)) return std::nullopt;
  return o_.map_sigma_per_spread * *spread;
}

TrackerOptions OnboardLocator::TrackerForThisFrame() const {
  TrackerOptions t = o_.tracker;
  if (const auto s = learned_map_sigma()) t.map_sigma_m = *s;
  return t;
}

}  // namespace navmark::client::track
