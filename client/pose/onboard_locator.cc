#include "client/pose/onboard_locator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/features2d.hpp>

#include "client/pose/keypoints.h"
#include "client/scale_filter.h"
#include "common/camera_pose.h"

namespace navmark::client::pose {
namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

OnboardLocator::OnboardLocator(TileCache* cache, common::PinholeIntrinsics camera,
                               common::CameraMount mount, LocatorOptions options)
    : cache_(cache), camera_(camera), mount_(mount), o_(std::move(options)) {}

common::StatusOr<const v1::LandmarkColumns*> OnboardLocator::Tile(const common::TileId& t) {
  const uint64_t key = common::PackTileId(t);
  auto it = tiles_.find(key);
  if (it == tiles_.end()) {
    auto got = cache_->Get(t, o_.query);
    if (got.ok()) {
      it = tiles_.emplace(key, std::move(*got->response.mutable_landmarks())).first;
    } else if (got.status().code() == common::StatusCode::kNotFound) {
      it = tiles_.emplace(key, std::nullopt).first;
    } else {
      return got.status();
    }
  }
  return it->second ? &*it->second : nullptr;
}

FrameFeatures DetectFeatures(const cv::Mat& grey, common::DescriptorKind kind, int max_features) {
  FrameFeatures f;
  const auto t0 = Clock::now();
  // The same detectors and settings as ingest (server/ingest/feature_detector.cc).
  static thread_local cv::Ptr<cv::BRISK> brisk = cv::BRISK::create();
  static thread_local cv::Ptr<cv::AKAZE> akaze = cv::AKAZE::create();
  switch (kind) {
    case common::DescriptorKind::kBrisk:
      brisk->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
      break;
    case common::DescriptorKind::kAkaze:
      akaze->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
      break;
    case common::DescriptorKind::kOrb:
      cv::ORB::create(std::max(500, max_features))
          ->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
      break;
    case common::DescriptorKind::kSift:
      break;
  }
  f.extract_ms = Ms(t0);
  return f;
}

common::StatusOr<LocateResult> OnboardLocator::Locate(const cv::Mat& grey, const PosePrior& prior) {
  // A query without a kind (which the tile service refuses) detects with ingest's default, BRISK.
  const common::DescriptorKind kind = o_.query.kind() == v1::DESCRIPTOR_KIND_UNSPECIFIED
                                          ? common::DescriptorKind::kBrisk
                                          : common::DescriptorKind(o_.query.kind());
  return Locate(DetectFeatures(grey, kind, o_.max_keypoints), prior);
}

common::StatusOr<LocateResult> OnboardLocator::Locate(const FrameFeatures& features,
                                                      const PosePrior& prior) {
  LocateResult out;
  const auto t_load = Clock::now();
  if (tiles_.size() > 512) tiles_.clear();  // bounded memory on long flights
  const double lat = common::RadToDeg(prior.body.lat), lon = common::RadToDeg(prior.body.lon);
  // Terrain height from the landmarks of the tile under the aircraft (no DEM on board).
  NAVMARK_ASSIGN_OR_RETURN(const common::TileId nadir, common::TileForLonLat(lon, lat, o_.zoom));
  NAVMARK_ASSIGN_OR_RETURN(const v1::LandmarkColumns* under, Tile(nadir));
  if (!under || under->height_m_size() == 0) {
    LocateResult r;
    r.track.reason = "no cached landmarks under the aircraft (tile " + common::ToString(nadir) +
                     "): preload this area";
    r.tiles_missing = 1;
    return r;
  }
  double terrain = 0;
  for (double h : under->height_m()) terrain += h;
  terrain /= under->height_m_size();
  const double agl = prior.body.height - terrain;
  if (!(agl > 1)) {
    LocateResult r;
    r.track.reason = "the INS height is below the landmarks' terrain";
    return r;
  }
  // Footprint radius: the image diagonal's ground half-extent at this height, tilted by the
  // mount, plus 3 sigma of the prior position.
  const double half_diag =
      std::hypot(camera_.width, camera_.height) / 2 / std::sqrt(camera_.fx * camera_.fy);
  const Eigen::Vector3d axis_body = mount_.R_cam_body * Eigen::Vector3d::UnitZ();
  const double off_nadir = std::acos(std::clamp(axis_body.z(), -1.0, 1.0));
  const double reach = agl * std::tan(std::min(1.3, off_nadir + std::atan(half_diag))) +
                       3 * std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  const double dlat = reach / 111320.0, dlon = reach / (111320.0 * std::cos(prior.body.lat));
  NAVMARK_ASSIGN_OR_RETURN(auto nw, common::TileForLonLat(lon - dlon, lat + dlat, o_.zoom));
  NAVMARK_ASSIGN_OR_RETURN(auto se, common::TileForLonLat(lon + dlon, lat - dlat, o_.zoom));
  // Scale window the camera can resolve at this height (§5.5.5).
  ScaleWindow window{0, 0};
  if (o_.scale_filter) {
    NAVMARK_ASSIGN_OR_RETURN(window, ResolvableLandmarkScales(camera_, agl, o_.min_keypoint_px));
  }
  struct Ref {
    const v1::LandmarkColumns* cols;
    int i;
    uint8_t rank;
  };
  std::vector<Ref> refs;
  double db_min_scale = 1e300;
  for (uint32_t x = nw.x; x <= se.x; ++x) {
    for (uint32_t y = nw.y; y <= se.y; ++y) {
      NAVMARK_ASSIGN_OR_RETURN(const v1::LandmarkColumns* c, Tile({o_.zoom, x, y}));
      if (!c) {
        ++out.tiles_missing;
        continue;
      }
      ++out.tiles;
      for (int i = 0; i < c->id_size(); ++i) {
        const double s = c->abs_scale_m(i);
        if (o_.scale_filter && (s < window.min_m || s > window.max_m)) continue;
        refs.push_back({c, i, uint8_t(c->navrank()[i])});
        db_min_scale = std::min(db_min_scale, s);
      }
    }
  }
  if (int(refs.size()) > o_.max_landmarks) {
    std::partial_sort(refs.begin(), refs.begin() + o_.max_landmarks, refs.end(),
                      [](const Ref& a, const Ref& b) { return a.rank > b.rank; });
    refs.resize(o_.max_landmarks);
  }
  Landmarks lm;
  {
    v1::LandmarkColumns merged;
    for (const Ref& r : refs) {
      const auto& c = *r.cols;
      merged.add_id(c.id(r.i));
      merged.add_lat_deg(c.lat_deg(r.i));
      merged.add_lon_deg(c.lon_deg(r.i));
      merged.add_height_m(c.height_m(r.i));
      merged.add_abs_scale_m(c.abs_scale_m(r.i));
      merged.add_orientation_deg(c.orientation_deg(r.i));
      merged.add_response(c.response(r.i));
      merged.mutable_navrank()->push_back(char(r.rank));
      merged.add_sigma_h_m(c.sigma_h_m(r.i));
      merged.add_sigma_v_m(c.sigma_v_m(r.i));
      merged.set_descriptor_bytes(c.descriptor_bytes());
      merged.mutable_descriptors()->append(c.descriptors(), size_t(r.i) * c.descriptor_bytes(),
                                           c.descriptor_bytes());
    }
    NAVMARK_RETURN_IF_ERROR(lm.Append(merged));
  }
  out.landmarks = int(lm.size());
  out.load_ms = Ms(t_load);

  // Keypoints: the j strongest not finer than the database.
  const std::vector<cv::KeyPoint>& kps = features.keypoints;
  const cv::Mat& desc = features.descriptors;
  std::vector<bool> keep;
  if (o_.scale_filter && !refs.empty()) {
    std::vector<float> sizes;
    for (const auto& k : kps) sizes.push_back(k.size);
    const double gsd = agl / std::sqrt(camera_.fx * camera_.fy);
    keep = KeypointsNotFinerThanDatabase(sizes, gsd, db_min_scale);
  }
  const ImageKeypoints ik =
      StrongestKeypoints(kps, desc, size_t(o_.max_keypoints), keep.empty() ? nullptr : &keep);
  out.keypoints = int(ik.size());
  out.extract_ms = features.extract_ms;
  out.track = TrackFrame(ik, lm, camera_, mount_, prior, o_.tracker);
  return out;
}

}  // namespace navmark::client::pose
