// Wide-area search end to end on a short simulated flight over a synthetic world (a textured
// plane: no GDAL, so the onboard-only build runs it): the INS
// prior is kilometres off; the true cell becomes the confident peak within a stated number of
// frames; the handover to fine tracking with that cell as the prior produces a fix.
#include "client/search/wide_area_search.h"

#include <gtest/gtest.h>

#include <memory>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <optional>

#include "client/track/fine_tracker.h"
#include "common/camera_pose.h"
#include "support/plane_world.h"
#include "support/test_files.h"

namespace navmark::client::search {
namespace {

using common::DegToRad;
using common::RadToDeg;

// One world, grid and reference set for every test (rendering it is the slow part).
struct World {
  std::unique_ptr<testing::PlaneWorld> plane;
  common::PinholeIntrinsics cam;
  double agl = 1200, gsd = 2.4;
  common::Geodetic start;
  std::optional<SearchGrid> grid;
  std::vector<v1::LandmarkColumns> cells;
  SearchReference ref;
  cv::Ptr<cv::BRISK> brisk = cv::BRISK::create();
};

World* MakeWorld() {
  auto* w = new World;
  // A 9.6 x 9.6 km world at 2.4 m, 480 m above the ellipsoid (its corner where the GeoTIFF this
  // test once wrote had it, so that the flight crosses the same search cells).
  const int side = 4000;
  const double gsd = w->gsd;
  const cv::Mat tex = testing::MakeTexture(side, side, 77);
  w->plane = std::make_unique<testing::PlaneWorld>(
      tex, common::Geodetic{DegToRad(46.9535292), DegToRad(-99.0), 480}, gsd);

  // Camera: 640 x 480, 2.4 m pixels from 1200 m.
  common::PinholeIntrinsics& cam = w->cam;
  cam = common::PinholeIntrinsics::Centred(640, 480, 500);
  const double agl = w->agl;
  const common::Geodetic centre = w->plane->Ground(side / 2.0, side / 2.0);
  auto zoom = SearchZoom(cam, agl, RadToDeg(centre.lat));
  EXPECT_TRUE(zoom.ok());
  EXPECT_EQ(*zoom, 14);  // footprint 1.5 x 1.2 km; zoom 14 tiles are 1.67 km here

  // The INS believes the aircraft is 2.5 km from where it is, sigma 1.5 km.
  // The start: 1500 m south and 800 m east of the centre (texture pixels, 2.4 m each).
  w->start = w->plane->Ground(side / 2.0 + 800 / gsd, side / 2.0 + 1500 / gsd);
  const common::Geodetic ins0 = common::LocalNed(w->start).FromNed({2000, -1500, 0});
  auto grid = SearchGrid::Around(RadToDeg(ins0.lat), RadToDeg(ins0.lon), 1500, 1500, *zoom);
  EXPECT_TRUE(grid.ok());
  w->grid = *grid;

  // The database: BRISK over the world, binned by cell, as the cache would hold it.
  auto& brisk = w->brisk;
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  brisk->detectAndCompute(tex, cv::noArray(), kps, desc);
  auto& cells = w->cells;
  cells.resize(size_t(grid->size()));
  for (size_t i = 0; i < kps.size(); ++i) {
    const common::Geodetic g = w->plane->Ground(kps[i].pt.x, kps[i].pt.y);
    const int c = grid->CellOf(RadToDeg(g.lat), RadToDeg(g.lon));
    if (c < 0) continue;
    auto& t = cells[c];
    t.add_id(int64_t(i) + 1);
    t.add_lat_deg(RadToDeg(g.lat));
    t.add_lon_deg(RadToDeg(g.lon));
    t.add_height_m(g.height);
    t.add_abs_scale_m(float(kps[i].size * gsd));
    t.add_orientation_deg(0);
    t.add_response(kps[i].response);
    t.mutable_navrank()->push_back(char(std::min(127.0f, kps[i].response)));
    t.add_sigma_h_m(1);
    t.add_sigma_v_m(1);
    t.set_descriptor_bytes(desc.cols);
    t.mutable_descriptors()->append(desc.ptr<char>(int(i)), desc.cols);
  }
  std::vector<const v1::LandmarkColumns*> tiles;
  for (const auto& t : cells) tiles.push_back(&t);
  w->ref = BuildSearchReference(*grid, tiles, 40000, 0, 0);
  EXPECT_GT(w->ref.size(), 10000u);
  return w;
}

World& TheWorld() {
  // Destroyed at exit, so that its temporary folder is removed.
  static const std::unique_ptr<World> w(MakeWorld());
  return *w;
}

struct FlightResult {
  int first_confident = -1;
  bool confident_was_true = false;
  int true_cell = -1, final_peak = -1;
  double posterior_sum = 0;
  SearchStep handover;
  common::Geodetic truth;
  common::Geodetic centre_truth;  // ground under the image centre at the handover
};

// Fly east at 60 m/s, a frame a second, searching with each frame's 1,000 strongest keypoints.
FlightResult Fly(WideAreaSearch& search, int frames, bool random_queries = false) {
  World& w = TheWorld();
  const auto mount = common::CameraMount::Downward(0);
  FlightResult out;
  common::Geodetic truth, prev;
  cv::RNG rng(5);
  for (int f = 0; f < frames; ++f) {
    // East at 60 m/s, agl above the plane.
    const Eigen::Vector3d s0 = common::LocalNed(w.plane->Ground(0, 0)).ToNed(w.start);
    truth = w.plane->Above(s0.y() / w.gsd + 60.0 * f / w.gsd, -s0.x() / w.gsd, w.agl);
    const common::Attitude att{0.01, -0.02, DegToRad(90)};
    const common::CameraPose pose = common::CameraPoseFromBody(truth, att, mount);
    const cv::Mat img =
        testing::PlaneWorld::Sensor(w.plane->Render(w.cam, pose), 0.5, 1.0, 2, uint64_t(f));
    std::vector<cv::KeyPoint> q;
    cv::Mat qd;
    w.brisk->detectAndCompute(img, cv::noArray(), q, qd);
    std::vector<int> order(q.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int i, int j) { return q[i].response > q[j].response; });
    order.resize(std::min<size_t>(order.size(), 1000));
    cv::Mat top(int(order.size()), qd.cols, CV_8U);
    std::vector<float> xy;
    for (size_t i = 0; i < order.size(); ++i) {
      qd.row(order[i]).copyTo(top.row(int(i)));
      xy.push_back(q[order[i]].pt.x);
      xy.push_back(q[order[i]].pt.y);
    }
    if (random_queries) {
      rng.fill(top, cv::RNG::UNIFORM, 0, 256);
      for (float& v : xy) v = float(rng.uniform(0.0, 480.0));
    }
    const Eigen::Vector3d d = f ? common::LocalNed(prev).ToNed(truth) : Eigen::Vector3d::Zero();
    const SearchStep s = search.Step(top.data, size_t(top.rows), d.x(), d.y(), 4, 4, xy.data(),
                                     w.cam.width, w.cam.height);
    out.true_cell = w.grid->CellOf(RadToDeg(truth.lat), RadToDeg(truth.lon));
    if (s.confident && out.first_confident < 0) {
      out.first_confident = f;
      out.confident_was_true = s.handover_cell == out.true_cell;
      out.handover = s;
      const Eigen::Vector3d ray =
          pose.R_cam_ecef * w.cam.Ray({(w.cam.width - 1) / 2.0, (w.cam.height - 1) / 2.0});
      const auto hit = w.plane->Intersect(pose.center_ecef, ray.normalized());
      if (hit) out.centre_truth = *hit;
    }
    prev = truth;
  }
  out.truth = truth;
  out.final_peak = search.filter().Peak();
  out.posterior_sum =
      std::accumulate(search.filter().posterior().begin(), search.filter().posterior().end(), 0.0);
  return out;
}

// The seed's algorithm: exact 2-NN, plain handover rule.
TEST(WideAreaSearch, FindsTheTrueCellAndHandsOverToFineTracking) {
  World& w = TheWorld();
  SearchOptions o;
  o.index = SearchIndex::kExact;
  o.check = false;
  auto made = WideAreaSearch::Create(*w.grid, w.ref, o);
  ASSERT_TRUE(made.ok()) << made.status().message();
  WideAreaSearch& search = **made;
  const int frames = 8, needed = 6;
  const FlightResult r = Fly(search, frames);
  ASSERT_GE(r.first_confident, 0) << "no confident peak in " << frames << " frames";
  EXPECT_LT(r.first_confident, needed);
  EXPECT_TRUE(r.confident_was_true) << "a confident peak must be the true cell";
  EXPECT_EQ(r.final_peak, r.true_cell);
  EXPECT_NEAR(r.posterior_sum, 1, 1e-9);
  const auto& grid = w.grid;
  const auto& cells = w.cells;
  const auto& cam = w.cam;
  const double gsd = w.gsd, agl = w.agl;
  const common::Geodetic truth = r.truth;
  const auto mount = common::CameraMount::Downward(0);
  auto& brisk = w.brisk;

  // Handover: fine tracking with the peak cell's centre as the prior.
  const auto b = grid->Bounds(r.final_peak);
  track::PosePrior prior;
  prior.body = {DegToRad((b.min_lat + b.max_lat) / 2), DegToRad((b.min_lon + b.max_lon) / 2),
                truth.height + 5};
  prior.attitude = {0.01 + 0.001, -0.02 - 0.001, DegToRad(90.05)};
  const double sc = grid->cell_m() / 2;
  prior.cov_ned = Eigen::Vector3d(sc * sc, sc * sc, 100).asDiagonal();
  prior.attitude_sigma_rad = DegToRad(0.1);
  match::Landmarks lm;
  for (const auto& t : cells) ASSERT_TRUE(lm.Append(t).ok());
  const cv::Mat img =
      w.plane->Render(w.cam, common::CameraPoseFromBody(truth, {0.01, -0.02, DegToRad(90)}, mount));
  std::vector<cv::KeyPoint> q;
  cv::Mat qd;
  brisk->detectAndCompute(img, cv::noArray(), q, qd);
  match::ImageKeypoints ik;
  ik.descriptor_bytes = qd.cols;
  for (int i = 0; i < int(q.size()); ++i) {
    ik.pixel.emplace_back(q[i].pt.x, q[i].pt.y);
    ik.size_px.push_back(q[i].size);
    ik.response.push_back(q[i].response);
    ik.descriptors.insert(ik.descriptors.end(), qd.ptr<uint8_t>(i), qd.ptr<uint8_t>(i) + qd.cols);
  }
  track::TrackerOptions to;
  to.max_prior_sigmas = 4;
  const auto fix = track::TrackFrame(ik, lm, cam, mount, prior, to);
  ASSERT_TRUE(fix.fix) << fix.reason;
  EXPECT_LT(common::LocalNed(truth).ToNed(fix.body).head<2>().norm(),
            2 * gsd + agl * DegToRad(0.1));
}

// The default: the inverted-file index and the geometric check. The check hands over sooner
// (two checked frames instead of three stable ones) and puts the prior within metres.
TEST(WideAreaSearch, IndexAndGeometricCheckHandOverAtTheTruePosition) {
  World& w = TheWorld();
  SearchOptions o;  // IVF, nprobe 16, check on
  o.nominal_gsd_m = w.gsd;
  auto made = WideAreaSearch::Create(*w.grid, w.ref, o);
  ASSERT_TRUE(made.ok()) << made.status().message();
  EXPECT_GT((*made)->index_build_ms(), 0);
  EXPECT_TRUE((*made)->reference().descriptors.empty()) << "the index holds the codes";
  const FlightResult r = Fly(**made, 6);
  ASSERT_GE(r.first_confident, 0) << "no confident handover in 6 frames";
  EXPECT_LE(r.first_confident, 2);
  EXPECT_TRUE(r.confident_was_true);
  EXPECT_GE(r.handover.check_inliers, o.check_min_inliers);
  const double err = common::LocalNed(r.centre_truth)
                         .ToNed({DegToRad(r.handover.centre_lat_deg),
                                 DegToRad(r.handover.centre_lon_deg), r.centre_truth.height})
                         .head<2>()
                         .norm();
  EXPECT_LT(err, 3 * w.gsd) << "the similarity's image centre is off by " << err << " m";
}

// Votes from descriptors that match nothing agree on no similarity: the check never passes,
// so there is no handover.
TEST(WideAreaSearch, GeometricCheckRefusesRandomVotes) {
  World& w = TheWorld();
  SearchOptions o;
  o.nominal_gsd_m = w.gsd;
  auto made = WideAreaSearch::Create(*w.grid, w.ref, o);
  ASSERT_TRUE(made.ok());
  const FlightResult r = Fly(**made, 5, /*random_queries=*/true);
  EXPECT_EQ(r.first_confident, -1);
}

TEST(WideAreaSearch, RefusesAnEmptyReferenceSet) {
  auto grid = SearchGrid::Around(47, -99, 1000, 1000, 14);
  ASSERT_TRUE(grid.ok());
  auto made = WideAreaSearch::Create(*grid, SearchReference{});
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.status().message().find("reference set is empty"), std::string::npos);
}

}  // namespace
}  // namespace navmark::client::search
