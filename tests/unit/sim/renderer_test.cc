// The renderer's geometry against the camera model: what a world point projects to is where
// the renderer drew it, on flat ground and on a DEM, nadir and oblique, with distortion; and a
// corner found in a rendered frame, cast back to the ground with the true pose, is where the
// orthoimage has it.
#include "sim/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "support/raster_fixtures.h"

namespace navmark::sim {
namespace {

using common::DegToRad;
using common::RadToDeg;

// UTM 14N, 1 m pixels, upper-left corner at (500000, 5200000): about 46.95 N, 99 W.
constexpr double kX0 = 500000, kY0 = 5200000;
constexpr int kSide = 2400;

struct Blob {
  double col, row;
};

cv::Mat BlobImage(std::vector<Blob>* blobs) {
  cv::Mat img(kSide, kSide, CV_32F, cv::Scalar(20));
  const double sigma = 5;  // orthoimage pixels
  for (int r = 150; r < kSide - 150; r += 120) {
    for (int c = 150; c < kSide - 150; c += 120) {
      // Off the pixel grid on purpose, so a half-pixel convention error shows.
      const Blob b{c + 0.37 * ((r / 120) % 3), r + 0.29 * ((c / 120) % 4)};
      blobs->push_back(b);
      for (int y = int(b.row) - 20; y <= int(b.row) + 20; ++y) {
        for (int x = int(b.col) - 20; x <= int(b.col) + 20; ++x) {
          const double d2 = (x - b.col) * (x - b.col) + (y - b.row) * (y - b.row);
          img.at<float>(y, x) += float(220 * std::exp(-d2 / (2 * sigma * sigma)));
        }
      }
    }
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);
  return out;
}

cv::Mat CornerImage() {
  // Separate sharp-edged rotated squares: clean corners that sit at the same place at any
  // resolution, no two closer than the refinement window.
  cv::Mat img(kSide, kSide, CV_8U, cv::Scalar(60));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> size(18, 30), angle(0, 90), grey(150, 255), jit(-8, 8);
  for (int r = 50; r < kSide - 50; r += 70) {
    for (int c = 50; c < kSide - 50; c += 70) {
      cv::RotatedRect rr({float(c + jit(rng)), float(r + jit(rng))},
                         {float(size(rng)), float(size(rng))}, float(angle(rng)));
      cv::Point2f p[4];
      rr.points(p);
      std::vector<cv::Point> pts;
      // fillConvexPoly with 8 fractional bits: edges placed to 1/256 px.
      for (auto& q : p) pts.emplace_back(int(std::lround(q.x * 256)), int(std::lround(q.y * 256)));
      cv::fillConvexPoly(img, pts, cv::Scalar(grey(rng)), cv::LINE_AA, 8);
    }
  }
  return img;
}

std::string WriteOrtho(const testing::TempDir& dir, const cv::Mat& img) {
  testing::GeoTiffSpec spec;
  spec.geotransform = {kX0, 1, 0, kY0, 0, -1};
  spec.srs = "EPSG:32614";
  const std::string path = dir.Path("ortho.tif");
  EXPECT_TRUE(testing::WriteGeoTiff(path, img, spec));
  return path;
}

std::string WriteHillyDem(const testing::TempDir& dir) {
  // 30 m posts, hills of +/- 120 m around 450 m MSL.
  const int n = 100;
  cv::Mat dem(n, n, CV_32F);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      dem.at<float>(r, c) = float(450 + 120 * std::sin(c * 30 / 400.0) * std::cos(r * 30 / 330.0));
    }
  }
  testing::GeoTiffSpec spec;
  spec.geotransform = {kX0 - 300, 30, 0, kY0 + 300, 0, -30};
  spec.srs = "EPSG:32614";
  const std::string path = dir.Path("dem.tif");
  EXPECT_TRUE(testing::WriteGeoTiff(path, dem, spec));
  return path;
}

// Iterated intensity centroid in a window, background removed.
Eigen::Vector2d Centroid(const cv::Mat& img, Eigen::Vector2d c, int radius) {
  for (int it = 0; it < 6; ++it) {
    double sw = 0, sx = 0, sy = 0;
    for (int y = int(c.y()) - radius; y <= int(c.y()) + radius; ++y) {
      for (int x = int(c.x()) - radius; x <= int(c.x()) + radius; ++x) {
        if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
        const float v = img.at<float>(y, x);
        if (std::isnan(v)) continue;
        const double w = std::max(0.0, double(v) - 20.5);
        sw += w;
        sx += w * x;
        sy += w * y;
      }
    }
    if (sw <= 0) break;
    c = {sx / sw, sy / sw};
  }
  return c;
}

struct Scene {
  testing::TempDir dir;
  std::unique_ptr<Orthoimage> ortho;
  std::unique_ptr<Terrain> terrain;
  std::shared_ptr<const geodata::GeoidGrid> geoid;
};

common::Geodetic CentreOf(const Orthoimage& o, double agl, const Terrain& t) {
  auto ll = o.LatLonOf(kSide / 2.0, kSide / 2.0);
  EXPECT_TRUE(ll.ok());
  const double h = t.HeightAt(ll->x(), ll->y());
  return {DegToRad(ll->x()), DegToRad(ll->y()), h + agl};
}

struct Case {
  const char* name;
  bool dem;
  double tilt_deg;
  double k1;
};

class BlobGeometry : public ::testing::TestWithParam<Case> {};

TEST_P(BlobGeometry, ProjectedBlobsLandWhereRendered) {
  const Case tc = GetParam();
  Scene s;
  std::vector<Blob> blobs;
  auto ortho = Orthoimage::Open(WriteOrtho(s.dir, BlobImage(&blobs)));
  ASSERT_TRUE(ortho.ok()) << ortho.status().ToString();
  s.ortho = std::move(*ortho);
  EXPECT_LT(s.ortho->table_error_px(), 0.01);
  auto geoid = LoadGeoid();
  ASSERT_TRUE(geoid.ok()) << geoid.status().ToString();
  std::unique_ptr<Terrain> plane = std::make_unique<PlaneTerrain>(450.0, *geoid);
  if (tc.dem) {
    auto t = GridTerrain::FromDem(WriteHillyDem(s.dir), *geoid);
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    s.terrain = std::move(*t);
  } else {
    s.terrain = std::move(plane);
    plane = std::make_unique<PlaneTerrain>(450.0, *geoid);
  }
  // 2 m camera pixels over 1 m orthoimage pixels: the pyramid path is exercised.
  common::PinholeIntrinsics k = common::PinholeIntrinsics::FromFocalLength(5, 10, 640, 480);
  k.k1 = tc.k1;
  ASSERT_TRUE(k.Validate().ok());
  const common::Geodetic body = CentreOf(*s.ortho, 1000, *s.terrain);
  const common::Attitude att{DegToRad(3), DegToRad(-2), DegToRad(30)};
  // Oblique views look forward from a point behind the centre.
  common::Geodetic from = body;
  if (tc.tilt_deg > 0) {
    const common::LocalNed ned(body);
    const double back = 1000 * std::tan(DegToRad(tc.tilt_deg));
    from = ned.FromNed({-back * std::cos(att.yaw), -back * std::sin(att.yaw), 0});
    from.height = body.height;
  }
  const auto pose =
      common::CameraPoseFromBody(from, att, common::CameraMount::Downward(DegToRad(tc.tilt_deg)));
  Renderer renderer(*s.ortho, *s.terrain, k);
  RenderStats stats;
  const cv::Mat frame = renderer.Render(pose, &stats);
  EXPECT_GT(stats.coverage, 0.8);  // the view stays on the image

  int checked = 0, plane_would_miss = 0;
  double worst = 0;
  for (const Blob& b : blobs) {
    auto ll = s.ortho->LatLonOf(b.col, b.row);
    ASSERT_TRUE(ll.ok());
    const double h = s.terrain->HeightAt(ll->x(), ll->y());
    const Eigen::Vector3d x = common::GeodeticToEcef({DegToRad(ll->x()), DegToRad(ll->y()), h});
    const auto p = common::ProjectEcef(pose, k, x);
    if (!p || p->x() < 15 || p->y() < 15 || p->x() > k.width - 16 || p->y() > k.height - 16) {
      continue;
    }
    // Only blobs the frame shows whole.
    cv::Mat win = frame(cv::Rect(int(p->x()) - 10, int(p->y()) - 10, 21, 21));
    if (cv::countNonZero(win != win) > 0) continue;  // NaN != NaN
    const Eigen::Vector2d m = Centroid(frame, *p, 7);
    worst = std::max(worst, (m - *p).norm());
    ++checked;
    const double hp = plane->HeightAt(ll->x(), ll->y());
    const auto pp = common::ProjectEcef(
        pose, k, common::GeodeticToEcef({DegToRad(ll->x()), DegToRad(ll->y()), hp}));
    if (pp && (*pp - m).norm() > 3) ++plane_would_miss;
  }
  EXPECT_GE(checked, 12) << tc.name;
  EXPECT_LT(worst, 0.5) << tc.name << ": " << checked << " blobs";
  if (tc.dem) {
    // The relief matters: a renderer that ignored the DEM would miss most blobs by > 3 px.
    EXPECT_GT(plane_would_miss, checked / 2) << tc.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Views, BlobGeometry,
                         ::testing::Values(Case{"flat_nadir", false, 0, 0},
                                           Case{"flat_oblique", false, 20, 0},
                                           Case{"flat_oblique_distorted", false, 20, -0.08},
                                           Case{"flat_nadir_distorted", false, 0, -0.08},
                                           Case{"dem_nadir", true, 0, 0},
                                           Case{"dem_oblique_distorted", true, 20, -0.08}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(RendererFeatures, CornersCastBackWithinOneGsd) {
  Scene s;
  const cv::Mat ortho_img = CornerImage();
  auto ortho = Orthoimage::Open(WriteOrtho(s.dir, ortho_img));
  ASSERT_TRUE(ortho.ok());
  auto geoid = LoadGeoid();
  ASSERT_TRUE(geoid.ok());
  auto t = GridTerrain::FromDem(WriteHillyDem(s.dir), *geoid);
  ASSERT_TRUE(t.ok());
  // 1.5 m camera pixels.
  common::PinholeIntrinsics k = common::PinholeIntrinsics::FromFocalLength(10, 15, 800, 600);
  const common::Geodetic body = CentreOf(**ortho, 1000, **t);
  const auto pose = common::CameraPoseFromBody(body, {DegToRad(2), DegToRad(4), DegToRad(-50)},
                                               common::CameraMount::Downward(DegToRad(10)));
  Renderer renderer(**ortho, **t, k);
  const cv::Mat frame = ToGrey8(renderer.Render(pose));
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(frame, corners, 300, 0.05, 12);
  ASSERT_GT(corners.size(), 100u);
  const auto crit = cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3);
  cv::cornerSubPix(frame, corners, {4, 4}, {-1, -1}, crit);
  std::vector<double> err_gsd;
  for (const auto& c : corners) {
    const Eigen::Vector2d op = renderer.OrthoPixel(pose, {c.x, c.y});
    ASSERT_TRUE(std::isfinite(op.x()));
    // Where the orthoimage has this corner: refine from the cast-back position.
    std::vector<cv::Point2f> oc{cv::Point2f(float(op.x()), float(op.y()))};
    cv::cornerSubPix(ortho_img, oc, {5, 5}, {-1, -1}, crit);
    const double gsd = 1.5;  // camera GSD in metres; orthoimage pixels are 1 m
    err_gsd.push_back(std::hypot(oc[0].x - op.x(), oc[0].y - op.y()) / gsd);
  }
  std::sort(err_gsd.begin(), err_gsd.end());
  const double median = err_gsd[err_gsd.size() / 2];
  const double p90 = err_gsd[err_gsd.size() * 9 / 10];
  EXPECT_LT(median, 0.5) << "median error " << median << " GSD";
  EXPECT_LT(p90, 1.0) << "90th percentile " << p90 << " GSD";
}

TEST(Terrain, RayHitsThePlaneAtItsHeight) {
  auto geoid = LoadGeoid();
  ASSERT_TRUE(geoid.ok());
  PlaneTerrain plane(300, *geoid);
  const common::Geodetic above{DegToRad(47), DegToRad(-99), 2000};
  const Eigen::Vector3d o = common::GeodeticToEcef(above);
  // Straight down, and 40 degrees off.
  const Eigen::Matrix3d R_ned_ecef = common::EcefToNedAt(above).transpose();
  for (double off : {0.0, 40.0}) {
    const Eigen::Vector3d d =
        R_ned_ecef * Eigen::Vector3d(std::sin(DegToRad(off)), 0, std::cos(DegToRad(off)));
    auto g = plane.Intersect(o, d.normalized());
    ASSERT_TRUE(g.has_value());
    EXPECT_NEAR(g->height, plane.HeightAt(RadToDeg(g->lat), RadToDeg(g->lon)), 1e-3);
    // Up a ray: nothing.
    EXPECT_FALSE(plane.Intersect(o, -d.normalized()).has_value());
  }
}

}  // namespace
}  // namespace navmark::sim
