#include "client/navigator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "client/cache/cached_landmarks.h"
#include "client/cache/landmark_columns.h"
#include "client/match/keypoints.h"
#include "client/match/scale_filter.h"
#include "client/search/search_grid.h"
#include "client/track/terrain.h"
#include "common/camera_footprint.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"
#include "common/stopwatch.h"

namespace navmark::client {
namespace {

// One statement of the map's error for both: the fixes' reported covariance and the
// navigation solution's map state.
track::LocatorOptions WithMapError(const NavigatorOptions& o) {
  track::LocatorOptions l = o.locator;
  l.tracker.map_sigma_m = o.fusion.map_sigma_m;
  return l;
}

struct BuiltSearch {
  std::unique_ptr<search::WideAreaSearch> search;
  std::unique_ptr<search::TemplateSearch> templates;
  double agl_m = 0;
  std::vector<common::TileId> damaged;
};

// The cached landmarks over the search extent, binned into the grid's cells.
std::vector<v1::LandmarkColumns> BinIntoCells(
    const search::SearchGrid& grid, const std::vector<const v1::LandmarkColumns*>& tiles) {
  std::vector<v1::LandmarkColumns> cells(size_t(grid.size()));
  for (const v1::LandmarkColumns* t : tiles) {
    for (int i = 0; i < t->id_size(); ++i) {
      const int c = grid.CellOf(t->lat_deg(i), t->lon_deg(i));
      if (c >= 0) cache::AppendLandmarkRow(*t, i, &cells[size_t(c)]);
    }
  }
  return cells;
}

// The wide-area search over 3 sigma of the INS prior at `first`: cells at the zoom that bounds
// the nadir footprint (§4.2), reference landmarks from every cached tile the extent covers.
common::StatusOr<BuiltSearch> BuildSearch(cache::TileCache* cache, const NavigatorOptions& o,
                                          const common::PinholeIntrinsics& camera,
                                          const InsSample& first) {
  const track::LocatorOptions& lo = o.locator;
  const double sn = std::sqrt(std::max(1.0, first.var_n_m2));
  const double se = std::sqrt(std::max(1.0, first.var_e_m2));
  BuiltSearch built;
  // The preloaded tiles over the extent, and the terrain height from their landmarks.
  NAVMARK_ASSIGN_OR_RETURN(
      auto coarse, search::SearchGrid::Around(first.lat_deg, first.lon_deg, sn, se, lo.zoom));
  cache::CachedLandmarks cached(cache, lo.query, size_t(coarse.size()) + 1);
  std::vector<const v1::LandmarkColumns*> tiles;
  for (int c = 0; c < coarse.size(); ++c) {
    NAVMARK_ASSIGN_OR_RETURN(const v1::LandmarkColumns* t, cached.Tile(coarse.Tile(c)));
    if (t) tiles.push_back(t);
  }
  built.damaged = cached.damaged();
  const std::optional<double> terrain = track::MeanLandmarkHeight(tiles);
  if (!terrain) {
    return common::FailedPrecondition(
        "no cached landmarks in the search extent (3 sigma of the INS position): preload it "
        "first");
  }
  built.agl_m = first.height_m - *terrain;
  NAVMARK_ASSIGN_OR_RETURN(const int zoom, search::SearchZoom(camera, built.agl_m, first.lat_deg));
  NAVMARK_ASSIGN_OR_RETURN(auto grid,
                           search::SearchGrid::Around(first.lat_deg, first.lon_deg, sn, se, zoom));
  if (o.kind == common::DescriptorKind::kTemplate) {
    // Templates: one map of the extent, correlated with the rectified frame.
    NAVMARK_ASSIGN_OR_RETURN(
        built.templates, search::TemplateSearch::Create(grid, tiles, camera, *terrain, built.agl_m,
                                                        o.template_search));
    return built;
  }
  const std::vector<v1::LandmarkColumns> cells = BinIntoCells(grid, tiles);
  std::vector<const v1::LandmarkColumns*> ptrs;
  for (const auto& c : cells) ptrs.push_back(&c);
  double lo_scale = 0, hi_scale = 0;
  if (lo.scale_filter) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto w, match::ResolvableLandmarkScales(camera, built.agl_m, lo.min_keypoint_px));
    lo_scale = w.min_m;
    hi_scale = w.max_m;
  }
  auto ref = search::BuildSearchReference(grid, ptrs, o.search_k, lo_scale, hi_scale);
  if (ref.size() == 0) return common::FailedPrecondition("the search's reference set is empty");
  search::SearchOptions so = o.search_options;
  NAVMARK_ASSIGN_OR_RETURN(so.nominal_gsd_m, common::NadirGsd(camera, built.agl_m));
  NAVMARK_ASSIGN_OR_RETURN(built.search, search::WideAreaSearch::Create(grid, std::move(ref), so));
  return built;
}

// North and east (m) from the aircraft to the ground under the image centre, `agl` below, for
// the prior's attitude.
Eigen::Vector2d CentreOffsetNe(const common::PinholeIntrinsics& camera,
                               const common::CameraMount& mount, const track::PosePrior& prior,
                               double agl) {
  const common::CameraPose pose = common::CameraPoseFromBody(prior.body, prior.attitude, mount);
  const Eigen::Vector3d d = common::EcefToNedAt(prior.body) * pose.R_cam_ecef *
                            camera.Ray({(camera.width - 1) / 2.0, (camera.height - 1) / 2.0});
  if (d.z() <= 1e-3) return Eigen::Vector2d::Zero();  // at or above the horizon
  return d.head<2>() * (agl / d.z());
}

common::Geodetic InsPosition(const InsSample& s) {
  return {common::DegToRad(s.lat_deg), common::DegToRad(s.lon_deg), s.height_m};
}

}  // namespace

common::StatusOr<std::unique_ptr<Navigator>> Navigator::Start(
    cache::TileCache* cache, const common::PinholeIntrinsics& camera,
    const common::CameraMount& mount, NavigatorOptions options, const InsSample& first,
    const std::string& journal_path, const std::string& flight_name) {
  if (options.kind == common::DescriptorKind::kSift) {
    return common::InvalidArgument(
        "the aircraft matches binary descriptors (brisk, orb, akaze) or templates; a sift "
        "database cannot be used: ingest with --detector brisk|orb|akaze|template");
  }
  NAVMARK_RETURN_IF_ERROR(camera.Validate());
  BuiltSearch built;
  if (options.search) {
    NAVMARK_ASSIGN_OR_RETURN(built, BuildSearch(cache, options, camera, first));
  }
  NAVMARK_ASSIGN_OR_RETURN(auto journal, recorder::FlightJournal::Open(journal_path, flight_name));
  std::unique_ptr<Navigator> n(
      new Navigator(cache, camera, mount, std::move(options), std::move(journal)));
  n->search_ = std::move(built.search);
  n->template_search_ = std::move(built.templates);
  n->search_agl_m_ = built.agl_m;
  n->search_damaged_ = std::move(built.damaged);
  return n;
}

Navigator::Navigator(cache::TileCache* cache, const common::PinholeIntrinsics& camera,
                     const common::CameraMount& mount, NavigatorOptions options,
                     recorder::FlightJournal journal)
    : cache_(cache),
      camera_(camera),
      mount_(mount),
      o_(std::move(options)),
      locator_(cache, camera, mount, WithMapError(o_)),
      journal_(std::move(journal)),
      filter_(o_.fusion) {}

std::vector<common::TileId> Navigator::damaged_tiles() const {
  std::vector<common::TileId> all = search_damaged_;
  for (const auto& t : locator_.damaged_tiles()) {
    const bool known = std::any_of(all.begin(), all.end(), [&](const common::TileId& d) {
      return common::PackTileId(d) == common::PackTileId(t);
    });
    if (!known) all.push_back(t);
  }
  return all;
}

track::PosePrior Navigator::PriorFromIns(const InsSample& s) const {
  track::PosePrior prior;
  prior.body = InsPosition(s);
  prior.attitude = {common::DegToRad(s.roll_deg), common::DegToRad(s.pitch_deg),
                    common::DegToRad(s.yaw_deg)};
  prior.cov_ned << s.var_n_m2, s.cov_ne_m2, 0, s.cov_ne_m2, s.var_e_m2, 0, 0, 0, s.var_d_m2;
  prior.attitude_sigma_rad =
      common::DegToRad(std::max({s.sigma_roll_deg, s.sigma_pitch_deg, s.sigma_yaw_deg}));
  prior.ins_sigma_h_m = std::sqrt(std::max({s.var_n_m2, s.var_e_m2, 1.0}));
  return prior;
}

common::StatusOr<FrameOutcome> Navigator::Step(int64_t frame, double time_s, const cv::Mat& grey,
                                               const InsSample& ins) {
  FrameOutcome out;
  track::PosePrior prior = PriorFromIns(ins);
  // The navigation solution moves with the INS sample; a sample it cannot take (out of order,
  // not finite, a clock jump) is noted and the solution coasts on the last one.
  if (filter_.started()) {
    last_nav_position_ = filter_.position();
    last_nav_cov_ = filter_.position_cov_ned();
  }
  fusion::InsReading reading;
  reading.time_s = time_s;
  reading.position = prior.body;
  reading.cov_ned = prior.cov_ned;
  if (auto s = filter_.Predict(reading); !s.ok()) out.nav.ins_note = s.message();
  // Tracking holds while the last fix is recent and the solution's sigma is one tracking can
  // search; its prior is the fused solution.
  const Eigen::Matrix3d fused_cov = filter_.position_cov_ned();
  const double fused_sigma_h = std::sqrt(std::max(fused_cov(0, 0), fused_cov(1, 1)));
  const bool tracking = frames_since_fix_ <= o_.track_frames_after_fix &&
                        fused_sigma_h <= o_.max_track_sigma_m && filter_.started();
  if (tracking) {
    // Widened by twice the map's error per axis: the fixes' errors are correlated over tens
    // of seconds (the map under the footprint, the held attitude), so the solution can lag a
    // fix by more than its own sigma says, and tracking's window and its prior gate must not
    // refuse the frame for it.
    const double m = 2 * o_.fusion.map_sigma_m;
    prior.body = filter_.position();
    prior.cov_ned = fused_cov;
    prior.cov_ned.diagonal() += Eigen::Vector3d(m * m + 1, m * m + 1, 1);
  }
  attitude_correction_.setZero();
  if (tracking && o_.locator.tracker.attitude == track::AttitudeMode::kEstimate &&
      prior.attitude_sigma_rad > 0) {
    // The attitude too: every estimated fix measures the INS attitude error (its Jacobian),
    // and a slowly drifting error is known better after many frames than one frame knows it.
    attitude_correction_ = filter_.attitude_error();
    prior.attitude.roll = common::WrapPi(prior.attitude.roll - attitude_correction_.x());
    prior.attitude.pitch -= attitude_correction_.y();
    prior.attitude.yaw = common::WrapPi(prior.attitude.yaw - attitude_correction_.z());
    prior.attitude_sigma_rad =
        std::min(prior.attitude_sigma_rad, std::max(1e-6, filter_.attitude_sigma().maxCoeff()));
  }
  // Detected once, for the search and for tracking.
  NAVMARK_ASSIGN_OR_RETURN(const features::FrameFeatures features,
                           features::DetectFrameFeatures(grey, o_.kind, o_.locator.max_keypoints));
  out.tracked = (!search_ && !template_search_) || tracking;
  if (template_search_) {
    NAVMARK_RETURN_IF_ERROR(TemplateSearchStep(features, ins, tracking, prior, &out));
  }
  if (search_) {
    SearchStep(features, ins, &out);
    if (!tracking && out.search.confident) {
      HandOver(out.search, ins, &prior);
      out.handover = out.tracked = true;
    }
  }
  previous_ = ins;
  has_previous_ = true;
  recorder::FrameObservations obs;
  obs.frame = frame;
  obs.time_s = time_s;
  if (!out.tracked) {
    ++frames_since_fix_;
    FillNav(&out.nav);
    NAVMARK_RETURN_IF_ERROR(journal_.Append(obs));
    return out;
  }
  if (!out.handover || !template_search_) {
    NAVMARK_ASSIGN_OR_RETURN(out.locate, locator_.Locate(features, prior));
  }
  RecordTrack(out.locate, out.handover, prior, TerrainUnder(out.locate), &out.nav);
  if (out.locate.track.fix) camera_check_.Add(Evidence(out.locate, ins));
  if (template_search_ && tracking) FollowTrack(prior, &out);
  FillNav(&out.nav);
  const track::TrackResult& t = out.locate.track;
  obs.queried = t.queried;
  if (t.fix) {
    obs.inliers = t.inlier_ids;
    obs.outliers = t.outlier_ids;
  }
  NAVMARK_RETURN_IF_ERROR(journal_.Append(obs));
  return out;
}

Eigen::Vector3d Navigator::SearchDelta(const InsSample& ins, const track::PosePrior& prior,
                                       double agl_m) const {
  if (!has_previous_) return Eigen::Vector3d::Zero();
  // The search's cells hold the ground under the image centre (what it estimates), so the
  // posterior moves as that ground does: the body's INS delta plus the change of the centre's
  // offset from the nadir with the INS attitude. Rolling into a 28 degree bank at 1,500 m
  // swings it 800 m in one frame, which the body's delta alone would leave behind.
  Eigen::Vector3d d = common::LocalNed(InsPosition(previous_)).ToNed(InsPosition(ins));
  d.head<2>() += CentreOffsetNe(camera_, mount_, prior, agl_m) -
                 CentreOffsetNe(camera_, mount_, PriorFromIns(previous_), agl_m);
  return d;
}

void Navigator::SearchStep(const features::FrameFeatures& features, const InsSample& ins,
                           FrameOutcome* out) {
  // The INS delta since the previous frame moves the posterior (§4.3.4).
  const Eigen::Vector3d d = SearchDelta(ins, PriorFromIns(ins), search_agl_m_);
  const auto top =
      match::StrongestKeypoints(features.keypoints, features.descriptors, size_t(o_.search_f));
  std::vector<float> xy;
  xy.reserve(top.pixel.size() * 2);
  for (const auto& kp : top.pixel) {
    xy.push_back(float(kp.x()));
    xy.push_back(float(kp.y()));
  }
  out->searched = true;
  out->search = search_->Step(top.descriptors.data(), top.size(), d.x(), d.y(), ins.dvar_n_m2 + 1,
                              ins.dvar_e_m2 + 1, xy.data(), camera_.width, camera_.height);
}

void Navigator::FollowTrack(const track::PosePrior& prior, FrameOutcome* out) {
  out->event = "tracking";
  // Only a fix the navigation solution took steers the search.
  if (!out->locate.track.fix || (out->nav.fix != "used" && out->nav.fix != "reset")) return;
  // The fix keeps the search's posterior where the aircraft is: a lost lock then restarts from
  // there, and the peak the run reports follows the track. The search's cells hold the ground
  // under the image centre (in a bank, hundreds of metres from the nadir); near a cell's edge
  // the fix's own sigma (at least 5 m), not one frame's correlation, decides the side.
  const track::TrackResult& t = out->locate.track;
  const double sigma = std::max(5.0, std::sqrt(std::max(t.cov_ned(0, 0), t.cov_ned(1, 1))));
  track::PosePrior at = prior;
  at.body = t.body;
  at.attitude = t.attitude;
  const Eigen::Vector2d off =
      CentreOffsetNe(camera_, mount_, at, t.body.height - template_search_->terrain_height_m());
  const common::Geodetic c = common::LocalNed(t.body).FromNed({off.x(), off.y(), 0});
  template_search_->Observe(common::RadToDeg(c.lat), common::RadToDeg(c.lon), sigma);
  const search::SearchGrid& grid = template_search_->filter().grid();
  out->search.peak = template_search_->filter().Peak();
  out->search.peak_mass = template_search_->filter().PeakMass();
  out->search.confident =
      grid.CellOf(common::RadToDeg(c.lat), common::RadToDeg(c.lon)) == out->search.peak;
  out->search.handover_cell = out->search.peak;
}

common::Status Navigator::TemplateSearchStep(const features::FrameFeatures& features,
                                             const InsSample& ins, bool tracking,
                                             const track::PosePrior& prior, FrameOutcome* out) {
  if (!tracking) NAVMARK_RETURN_IF_ERROR(ReframeTemplateSearch(ins, prior, out));
  search::TemplateSearch& ts = *template_search_;
  const Eigen::Vector3d d = SearchDelta(ins, prior, prior.body.height - ts.terrain_height_m());
  NAVMARK_ASSIGN_OR_RETURN(const search::TemplateSearchStep st,
                           ts.Step(features.grey, camera_, mount_, prior.body, prior.attitude,
                                   d.x(), d.y(), ins.dvar_n_m2 + 1, ins.dvar_e_m2 + 1));
  out->searched = true;
  out->search.peak = st.peak;
  out->search.peak_mass = st.peak_mass;
  out->search.likelihood_ms = st.likelihood_ms;
  out->search.votes = st.cells;
  if (out->event.empty()) out->event = tracking ? "tracking" : "searching";
  if (tracking) return common::OkStatus();
  if (!st.has_candidate || st.peak_mass < o_.template_check_mass) {
    pending_check_ = false;
    return common::OkStatus();
  }
  return CheckCandidate(features, ins, prior, st, out);
}

common::Status Navigator::ReframeTemplateSearch(const InsSample& ins, const track::PosePrior& prior,
                                                FrameOutcome* out) {
  // Tracking just lost its lock: search again, from the last fix carried by the INS delta,
  // as wide as the INS error grown since, twice over (and a floor everywhere else, should
  // the track have been wrong): at the previous frame's solution, which this frame's INS
  // delta then moves. While searching otherwise: the solution as it coasts.
  const bool lost = frames_since_fix_ == o_.track_frames_after_fix + 1;
  const common::Geodetic body = lost ? last_nav_position_ : filter_.position();
  const Eigen::Matrix3d c = lost ? last_nav_cov_ : filter_.position_cov_ned();
  const double k = lost ? 2 : 1;
  const double sn = k * std::sqrt(std::max(c(0, 0), 1.0)),
               se = k * std::sqrt(std::max(c(1, 1), 1.0));
  // Flown out of the extent the search was built over (3 sigma of the solution no longer
  // inside its grid, on a long flight or as the INS error grows): built again around the
  // solution from the cache, half as wide again, so that it does not follow every frame.
  const search::SearchGrid& g = template_search_->filter().grid();
  bool inside = true;
  for (double dn : {-3 * sn, 3 * sn}) {
    for (double de : {-3 * se, 3 * se}) {
      const common::Geodetic q = common::LocalNed(body).FromNed({dn, de, 0});
      inside = inside && g.CellOf(common::RadToDeg(q.lat), common::RadToDeg(q.lon)) >= 0;
    }
  }
  if (!inside) {
    InsSample around = ins;
    around.lat_deg = common::RadToDeg(body.lat);
    around.lon_deg = common::RadToDeg(body.lon);
    around.var_n_m2 = 2.25 * sn * sn;
    around.var_e_m2 = 2.25 * se * se;
    NAVMARK_ASSIGN_OR_RETURN(BuiltSearch built, BuildSearch(cache_, o_, camera_, around));
    template_search_ = std::move(built.templates);
    for (const auto& t : built.damaged) search_damaged_.push_back(t);
    out->search_rebuilt = true;
  }
  if (lost || !inside) {
    // The ground under the image centre, which is what the search's cells hold.
    const Eigen::Vector2d off =
        CentreOffsetNe(camera_, mount_, prior, body.height - template_search_->terrain_height_m());
    const common::Geodetic at = common::LocalNed(body).FromNed({off.x(), off.y(), 0});
    template_search_->Restart(common::RadToDeg(at.lat), common::RadToDeg(at.lon), sn, se);
  }
  if (lost) out->event = "lost";
  return common::OkStatus();
}

common::Status Navigator::CheckCandidate(const features::FrameFeatures& features,
                                         const InsSample& ins, const track::PosePrior& prior,
                                         const search::TemplateSearchStep& st, FrameOutcome* out) {
  const search::TemplateSearch& ts = *template_search_;
  // The geometric check: fine template tracking at the peak cell's best shift, with the
  // coarse map's own uncertainty (two of its pixels).
  const common::Stopwatch clock;
  track::PosePrior at = prior;
  at.body = {common::DegToRad(st.body_lat_deg), common::DegToRad(st.body_lon_deg), ins.height_m};
  const double sc = std::max(30.0, 2 * ts.gsd_m());
  at.cov_ned = Eigen::Vector3d(sc * sc, sc * sc, std::max(1.0, ins.var_d_m2)).asDiagonal();
  NAVMARK_ASSIGN_OR_RETURN(track::LocateResult r, locator_.Locate(features, at));
  out->search.check_ms = clock.Ms();
  out->search.centre_lat_deg = st.centre_lat_deg;
  out->search.centre_lon_deg = st.centre_lon_deg;
  if (!r.track.fix) {
    pending_check_ = false;
    return common::OkStatus();
  }
  out->search.checked_cell = st.peak;
  out->search.check_inliers = r.track.inliers;
  // Confirmed when the previous frame's check, moved by the INS delta, lands within 3 of the
  // coarse map's sigmas of this one: a random agreement of templates does not repeat there.
  bool confirmed = false;
  if (pending_check_) {
    const Eigen::Vector3d dd = common::LocalNed(pending_ins_).ToNed(InsPosition(ins));
    const common::Geodetic moved = common::LocalNed(pending_body_).FromNed(dd);
    const Eigen::Vector3d gap = common::LocalNed(r.track.body).ToNed(moved);
    confirmed = std::hypot(gap.x(), gap.y()) < 3 * sc;
  }
  pending_check_ = true;
  pending_body_ = r.track.body;
  pending_ins_ = InsPosition(ins);
  if (!confirmed) {
    out->event = "candidate";
    return common::OkStatus();
  }
  pending_check_ = false;
  out->event = "handover";
  out->search.confident = true;
  out->search.handover_cell = st.peak;
  out->handover = out->tracked = true;
  out->locate = std::move(r);
  return common::OkStatus();
}

void Navigator::HandOver(const search::SearchStep& st, const InsSample& ins,
                         track::PosePrior* prior) const {
  const search::SearchGrid& grid = search_->filter().grid();
  if (st.checked_cell >= 0) {
    // After the geometric check: the ground its similarity puts under the image centre,
    // shifted back to the aircraft by the INS attitude's offset of that point from nadir (tens
    // of metres), with the check's own uncertainty.
    const Eigen::Vector2d off = CentreOffsetNe(camera_, mount_, *prior, search_agl_m_);
    prior->body = common::LocalNed(
                      {common::DegToRad(st.centre_lat_deg), common::DegToRad(st.centre_lon_deg), 0})
                      .FromNed({-off.x(), -off.y(), 0});
    prior->body.height = ins.height_m;
    const double sc = std::max(30.0, grid.cell_m() / 20);
    prior->cov_ned = Eigen::Vector3d(sc * sc, sc * sc, ins.var_d_m2).asDiagonal();
  } else {
    // On the posterior alone: the confident cell is the prior.
    const auto b = grid.Bounds(st.peak);
    prior->body = {common::DegToRad((b.min_lat + b.max_lat) / 2),
                   common::DegToRad((b.min_lon + b.max_lon) / 2), ins.height_m};
    const double sc = grid.cell_m() / 2;
    prior->cov_ned = Eigen::Vector3d(sc * sc, sc * sc, ins.var_d_m2).asDiagonal();
  }
}

void Navigator::RecordTrack(const track::LocateResult& r, bool handover,
                            const track::PosePrior& prior, double terrain_m, NavOutcome* nav) {
  if (!r.track.fix) {
    ++frames_since_fix_;
    return;
  }
  // The fix into the navigation solution, gated by its Mahalanobis distance there; one the
  // solution refuses does not hold tracking's lock either.
  // The filter carries the map's error as a state of its own: not in the fix's covariance.
  Eigen::Matrix3d cov = r.track.cov_ned;
  cov(0, 0) -= r.track.map_var_m2;
  cov(1, 1) -= r.track.map_var_m2;
  fusion::FixReading fix{r.track.body, cov, Eigen::Matrix3d::Zero()};
  if (r.track.attitude_estimated && r.track.image_measurement) {
    // What the image alone says of the pose: its attitude measures the INS attitude error
    // directly (the prior was the INS's minus the solution's estimate of it, so the image's
    // attitude minus the INS's is its offset from the prior minus that estimate).
    fix.position = r.track.image_body;
    fix.cov_ned = r.track.image_cov.topLeftCorner<3, 3>();
    fix.measures_attitude = true;
    fix.attitude_minus_ins = ImageAttitudeMinusIns(r.track);
    fix.cov_pose = r.track.image_cov;
  } else if (r.track.attitude_estimated) {
    // The INS attitude entered as a prior: its share of the fix, which the filter carries as
    // its attitude-error state, and the rest of the fix's covariance.
    fix.cov_ned = r.track.cov_ned_independent;
    fix.attitude_jacobian = r.track.attitude_jacobian;
    // Solved with the prior's attitude corrected by the solution's estimate x: fix - truth =
    // -J (INS error - x), so fix - J x is what the filter's model (-J INS error) describes.
    if (!attitude_correction_.isZero()) {
      fix.position =
          common::LocalNed(r.track.body).FromNed(-r.track.attitude_jacobian * attitude_correction_);
    }
  } else {
    // Solved with the INS attitude held: what that attitude's error does to the fix, -J
    // dtheta, with J the change of the ground under the image centre per radian (the fix
    // moves so that the same ground stays there).
    track::PosePrior at = prior;
    at.body = r.track.body;
    const double agl = r.track.body.height - terrain_m;
    constexpr double kStep = 1e-4;
    for (int k = 0; k < 3; ++k) {
      track::PosePrior a = at, b = at;
      double* pa[] = {&a.attitude.roll, &a.attitude.pitch, &a.attitude.yaw};
      double* pb[] = {&b.attitude.roll, &b.attitude.pitch, &b.attitude.yaw};
      *pa[k] += kStep;
      *pb[k] -= kStep;
      fix.attitude_jacobian.block<2, 1>(0, k) =
          (CentreOffsetNe(camera_, mount_, a, agl) - CentreOffsetNe(camera_, mount_, b, agl)) /
          (2 * kStep);
    }
  }
  fusion::FixDecision d = filter_.Update(fix);
  nav->fix = d.used ? "used" : "refused";
  nav->fix_d2 = d.mahalanobis2;
  nav->fix_reason = d.reason;
  if (!d.used && handover && d.mahalanobis2 > 0) {
    // The search found the aircraft (two agreeing checks over a posterior of many frames) where
    // the solution says it cannot be: the INS drifted beyond its error model. The search is
    // the independent one; the solution starts again there.
    const double off = common::HorizontalDistance(filter_.position(), r.track.body);
    d = filter_.Reset(fix);
    if (d.used) {
      char b[160];
      std::snprintf(b, sizeof b, "the search's handover lies %.0f m from the solution (d^2 %.0f",
                    off, nav->fix_d2);
      nav->fix = "reset";
      nav->fix_reason =
          std::string(b) +
          "): the INS drifted beyond its error model; the solution restarts at the fix";
    }
  }
  if (!d.used) {
    ++frames_since_fix_;
    return;
  }
  frames_since_fix_ = 0;
}

double Navigator::TerrainUnder(const track::LocateResult& r) const { return r.terrain_m; }

Eigen::Vector3d Navigator::ImageAttitudeMinusIns(const track::TrackResult& t) const {
  // Stated against the prior, which was the INS's attitude minus the solution's correction.
  return t.image_attitude_offset - attitude_correction_;
}

CameraEvidence Navigator::Evidence(const track::LocateResult& r, const InsSample& ins) const {
  const track::TrackResult& t = r.track;
  CameraEvidence e;
  const double terrain = TerrainUnder(r);
  e.fix_agl_m = t.body.height - terrain;
  e.ins_agl_m = ins.height_m - terrain;
  e.ins_height_sigma_m = std::sqrt(std::max(0.0, ins.var_d_m2));
  e.ins_attitude_sigma = {common::DegToRad(ins.sigma_roll_deg),
                          common::DegToRad(ins.sigma_pitch_deg),
                          common::DegToRad(ins.sigma_yaw_deg)};
  if (!t.attitude_estimated) return e;
  e.has_attitude = true;
  if (t.image_measurement) {
    e.attitude_minus_ins = ImageAttitudeMinusIns(t);
    e.image_attitude_sigma = t.image_cov.diagonal().tail<3>().cwiseMax(0).cwiseSqrt();
  } else {
    e.attitude_minus_ins = {common::WrapPi(t.attitude.roll - common::DegToRad(ins.roll_deg)),
                            t.attitude.pitch - common::DegToRad(ins.pitch_deg),
                            common::WrapPi(t.attitude.yaw - common::DegToRad(ins.yaw_deg))};
    e.image_attitude_sigma = t.attitude_sigma;
  }
  return e;
}

void Navigator::FillNav(NavOutcome* nav) const {
  nav->valid = filter_.started();
  if (!nav->valid) return;
  nav->position = filter_.position();
  // Once the flight has learned how far its map's landmarks disagree, the map's shared offset
  // in the solution's sigma is what the fixes carry for it (docs/aircraft.md, "The solution's
  // sigma with the learned map"); tracking's own prior keeps the filter's covariance.
  const auto learned = learned_map_sigma();
  nav->cov_ned = learned ? filter_.position_cov_ned_learned(*learned) : filter_.position_cov_ned();
  nav->velocity_error = filter_.velocity_error();
  nav->velocity_sigma = filter_.velocity_sigma();
  nav->attitude_error = filter_.attitude_error();
  nav->attitude_sigma = filter_.attitude_sigma();
  nav->map_error = filter_.map_error();
  nav->map_sigma = filter_.map_sigma();
  nav->map_off_probability = filter_.map_off_probability();
}

}  // namespace navmark::client
