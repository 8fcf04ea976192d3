// Wide-area search end to end on a short simulated flight over a synthetic world: the INS
// prior is kilometres off; the true cell becomes the confident peak within a stated number of
// frames; the handover to fine tracking with that cell as the prior produces a fix.
#include "client/wide_area_search.h"

#include <gtest/gtest.h>

#include <numeric>
#include <opencv2/features2d.hpp>

#include "client/pose/fine_tracker.h"
#include "common/camera_pose.h"
#include "server/ingest/raster_georef.h"
#include "sim/appearance.h"
#include "sim/renderer.h"
#include "support/raster_fixtures.h"

namespace navmark::client {
namespace {

using common::DegToRad;
using common::RadToDeg;

TEST(WideAreaSearch, FindsTheTrueCellAndHandsOverToFineTracking) {
  testing::TempDir dir;
  // A 9.6 x 9.6 km world at 2.4 m.
  const int side = 4000;
  const double gsd = 2.4;
  const cv::Mat tex = testing::MakeTexture(side, side, 77);
  testing::GeoTiffSpec spec;
  spec.geotransform = {500000, gsd, 0, 5200000, 0, -gsd};
  const std::string path = dir.Path("world.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(path, tex, spec));
  auto ortho = sim::Orthoimage::Open(path);
  auto geoid = sim::LoadGeoid();
  ASSERT_TRUE(ortho.ok() && geoid.ok());
  sim::PlaneTerrain terrain(480, *geoid);

  // Camera: 640 x 480, 2.4 m pixels from 1200 m.
  common::PinholeIntrinsics cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 500;
  cam.cx = 319.5;
  cam.cy = 239.5;
  const double agl = 1200;
  auto centre = (*ortho)->LatLonOf(side / 2.0, side / 2.0);
  ASSERT_TRUE(centre.ok());
  auto zoom = SearchZoom(cam, agl, centre->x());
  ASSERT_TRUE(zoom.ok());
  EXPECT_EQ(*zoom, 14);  // footprint 1.5 x 1.2 km; zoom 14 tiles are 1.67 km here

  // The INS believes the aircraft is 2.5 km from where it is, sigma 1.5 km.
  const common::LocalNed world(
      {DegToRad(centre->x()), DegToRad(centre->y()), terrain.HeightAt(centre->x(), centre->y())});
  const common::Geodetic start = world.FromNed({-1500, 800, 0});
  const common::Geodetic ins0 = common::LocalNed(start).FromNed({2000, -1500, 0});
  auto grid = SearchGrid::Around(RadToDeg(ins0.lat), RadToDeg(ins0.lon), 1500, 1500, *zoom);
  ASSERT_TRUE(grid.ok());

  // The database: BRISK over the world, binned by cell, as the cache would hold it.
  auto brisk = cv::BRISK::create();
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  brisk->detectAndCompute(tex, cv::noArray(), kps, desc);
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  auto georef = server::ingest::RasterGeoreference::FromDataset(*ds, "world");
  GDALClose(ds);
  std::vector<double> x, y;
  for (const auto& k : kps) {
    x.push_back(k.pt.x + 0.5);
    y.push_back(k.pt.y + 0.5);
  }
  ASSERT_TRUE(georef->PixelToLonLat(x, y).ok());
  std::vector<v1::LandmarkColumns> cells(grid->size());
  for (size_t i = 0; i < kps.size(); ++i) {
    const int c = grid->CellOf(y[i], x[i]);
    if (c < 0) continue;
    auto& t = cells[c];
    t.add_id(int64_t(i) + 1);
    t.add_lat_deg(y[i]);
    t.add_lon_deg(x[i]);
    t.add_height_m(terrain.HeightAt(y[i], x[i]));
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
  SearchReference ref = BuildSearchReference(*grid, tiles, 40000, 0, 0);
  ASSERT_GT(ref.size(), 10000u);
  WideAreaSearch search(*grid, ref);

  // Fly east at 60 m/s, a frame a second; search with each frame's 1,000 strongest keypoints.
  sim::Renderer renderer(**ortho, terrain, cam);
  const auto mount = common::CameraMount::Downward(0);
  const int frames = 8, needed = 6;
  int first_confident = -1;
  common::Geodetic truth, prev;
  for (int f = 0; f < frames; ++f) {
    truth = common::LocalNed(start).FromNed({0, 60.0 * f, 0});
    truth.height = terrain.HeightAt(RadToDeg(truth.lat), RadToDeg(truth.lon)) + agl;
    const common::Attitude att{0.01, -0.02, DegToRad(90)};
    sim::Appearance a;
    a.noise_sigma = 2;
    a.blur_sigma_px = 0.5;
    const cv::Mat img = sim::ApplyAppearance(
        renderer.Render(common::CameraPoseFromBody(truth, att, mount)), a, uint64_t(f));
    std::vector<cv::KeyPoint> q;
    cv::Mat qd;
    brisk->detectAndCompute(img, cv::noArray(), q, qd);
    std::vector<int> order(q.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int i, int j) { return q[i].response > q[j].response; });
    order.resize(std::min<size_t>(order.size(), 1000));
    cv::Mat top(int(order.size()), qd.cols, CV_8U);
    for (size_t i = 0; i < order.size(); ++i) qd.row(order[i]).copyTo(top.row(int(i)));
    const Eigen::Vector3d d = f ? common::LocalNed(prev).ToNed(truth) : Eigen::Vector3d::Zero();
    const SearchStep s = search.Step(top.data, size_t(top.rows), d.x(), d.y(), 4, 4);
    const int true_cell = grid->CellOf(RadToDeg(truth.lat), RadToDeg(truth.lon));
    if (s.confident && first_confident < 0) {
      first_confident = f;
      EXPECT_EQ(s.peak, true_cell) << "a confident peak must be the true cell (frame " << f << ")";
    }
    prev = truth;
  }
  ASSERT_GE(first_confident, 0) << "no confident peak in " << frames << " frames";
  EXPECT_LT(first_confident, needed);
  const int true_cell = grid->CellOf(RadToDeg(truth.lat), RadToDeg(truth.lon));
  EXPECT_EQ(search.filter().Peak(), true_cell);
  EXPECT_NEAR(
      std::accumulate(search.filter().posterior().begin(), search.filter().posterior().end(), 0.0),
      1, 1e-9);

  // Handover: fine tracking with the peak cell's centre as the prior.
  const auto b = grid->Bounds(search.filter().Peak());
  pose::PosePrior prior;
  prior.body = {DegToRad((b.min_lat + b.max_lat) / 2), DegToRad((b.min_lon + b.max_lon) / 2),
                truth.height + 5};
  prior.attitude = {0.01 + 0.001, -0.02 - 0.001, DegToRad(90.05)};
  const double sc = grid->cell_m() / 2;
  prior.cov_ned = Eigen::Vector3d(sc * sc, sc * sc, 100).asDiagonal();
  prior.attitude_sigma_rad = DegToRad(0.1);
  pose::Landmarks lm;
  for (const auto& t : cells) ASSERT_TRUE(lm.Append(t).ok());
  const cv::Mat img =
      renderer.Render(common::CameraPoseFromBody(truth, {0.01, -0.02, DegToRad(90)}, mount));
  std::vector<cv::KeyPoint> q;
  cv::Mat qd;
  brisk->detectAndCompute(sim::ToGrey8(img), cv::noArray(), q, qd);
  pose::ImageKeypoints ik;
  ik.descriptor_bytes = qd.cols;
  for (int i = 0; i < int(q.size()); ++i) {
    ik.pixel.emplace_back(q[i].pt.x, q[i].pt.y);
    ik.size_px.push_back(q[i].size);
    ik.response.push_back(q[i].response);
    ik.descriptors.insert(ik.descriptors.end(), qd.ptr<uint8_t>(i), qd.ptr<uint8_t>(i) + qd.cols);
  }
  pose::TrackerOptions to;
  to.max_prior_sigmas = 4;
  const auto fix = pose::TrackFrame(ik, lm, cam, mount, prior, to);
  ASSERT_TRUE(fix.fix) << fix.reason;
  EXPECT_LT(common::LocalNed(truth).ToNed(fix.body).head<2>().norm(),
            2 * gsd + agl * DegToRad(0.1));
}

}  // namespace
}  // namespace navmark::client
