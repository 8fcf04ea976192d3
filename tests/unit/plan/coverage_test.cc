#include "plan/coverage.h"

#include <gtest/gtest.h>
#include <ogrsf_frmts.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/geodesy.h"
#include "plan/coverage_map.h"
#include "support/test_files.h"

namespace navmark::plan {
namespace {

double Metres(const LonLat& a, const LonLat& b) {
  return common::GeodesicInverse(common::DegToRad(a.second), common::DegToRad(a.first),
                                 common::DegToRad(b.second), common::DegToRad(b.first))
      .distance_m;
}

// Signed area of a ring in (lon, lat): positive when counter-clockwise.
double SignedArea(const std::array<LonLat, 4>& r) {
  double a = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    const auto& p = r[i];
    const auto& q = r[(i + 1) % r.size()];
    a += p.first * q.second - q.first * p.second;
  }
  return a / 2;
}

TEST(FootprintsAlong, StationsEverySpacingAndTheEndOfTheCorridor) {
  // 10 km due north, then about 4 km due east.
  const std::vector<LonLat> line = {{-97.70, 47.30}, {-97.70, 47.3899}, {-97.647, 47.3899}};
  const double leg1 = Metres(line[0], line[1]), leg2 = Metres(line[1], line[2]);
  auto f = FootprintsAlong(line, 600, 450, 1000);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  const double total = leg1 + leg2;
  ASSERT_EQ(f->size(), static_cast<size_t>(std::ceil(total / 1000)) + 1) << total;
  // Tangent-plane lengths against the geodesic: a few millimetres over 14 km.
  EXPECT_NEAR(f->back().along_m, total, 0.05);
  EXPECT_NEAR(Metres(f->back().centre, line.back()), 0, 0.5);
  for (size_t i = 0; i < f->size(); ++i) {
    const auto& x = (*f)[i];
    EXPECT_EQ(x.index, static_cast<int>(i));
    if (i + 1 < f->size()) {
      EXPECT_DOUBLE_EQ(x.along_m, 1000.0 * i);
    }
    // The footprint is 600 m across and 450 m along, counter-clockwise.
    EXPECT_NEAR(Metres(x.corners[0], x.corners[1]), 600, 1.0) << i;
    EXPECT_NEAR(Metres(x.corners[1], x.corners[2]), 450, 1.0) << i;
    EXPECT_GT(SignedArea(x.corners), 0) << i;
  }
  // On the northbound leg the footprint's width runs east-west: its rear corners share a
  // latitude; on the eastbound leg they share a longitude.
  const auto& north = (*f)[3];
  EXPECT_NEAR(north.corners[0].second, north.corners[1].second, 1e-5);
  EXPECT_LT(north.corners[0].first, north.corners[1].first) << "rear-left is west of rear-right";
  const auto& east = f->back();
  EXPECT_NEAR(east.corners[0].first, east.corners[1].first, 1e-5);  // 0.75 m
  EXPECT_NEAR(Metres(north.centre, {-97.70, north.centre.second}), 0, 0.5) << "on the line";
}

TEST(FootprintsAlong, RefusesWhatIsNotACorridor) {
  EXPECT_FALSE(FootprintsAlong({{0, 0}}, 100, 100, 100).ok());
  EXPECT_FALSE(FootprintsAlong({{0, 0}, {0, 0}}, 100, 100, 100).ok());
  EXPECT_FALSE(FootprintsAlong({{0, 0}, {0, 1}}, 100, 100, 0).ok());
  EXPECT_FALSE(FootprintsAlong({{0, 0}, {0, 1}}, NAN, 100, 10).ok());
  EXPECT_FALSE(FootprintsAlong({{0, 0}, {0, 91}}, 100, 100, 10).ok());
  auto many = FootprintsAlong({{0, 0}, {10, 0}}, 100, 100, 0.5);
  EXPECT_EQ(many.status().code(), common::StatusCode::kResourceExhausted);
}

TEST(EstimateFootprintLandmarks, ATileCountsByTheShareOfItsAreaCovered) {
  const common::TileId t{15, 7300, 11400};
  const auto b = common::TileBounds(t);
  TileCoverage tile{t, 1000, {}, true};
  FootprintCoverage quarter, outside;
  const double mx = (b.min_lon + b.max_lon) / 2, my = (b.min_lat + b.max_lat) / 2;
  quarter.corners = {LonLat{b.min_lon, b.min_lat}, LonLat{mx, b.min_lat}, LonLat{mx, my},
                     LonLat{b.min_lon, my}};
  const double w = b.max_lon - b.min_lon;
  outside.corners = {LonLat{b.max_lon + w, b.min_lat}, LonLat{b.max_lon + 2 * w, b.min_lat},
                     LonLat{b.max_lon + 2 * w, b.max_lat}, LonLat{b.max_lon + w, b.max_lat}};
  std::vector<FootprintCoverage> fps = {quarter, outside};
  ASSERT_TRUE(EstimateFootprintLandmarks({tile}, 200, &fps).ok());
  EXPECT_NEAR(fps[0].landmarks, 250, 1e-6);
  EXPECT_FALSE(fps[0].blind);
  EXPECT_EQ(fps[1].landmarks, 0);
  EXPECT_TRUE(fps[1].blind);
  ASSERT_TRUE(EstimateFootprintLandmarks({tile}, 251, &fps).ok());
  EXPECT_TRUE(fps[0].blind) << "250 landmarks is under a usable count of 251";
}

CoverageLayers SomeLayers() {
  CoverageLayers l;
  l.usable_count = 50;
  for (uint32_t x = 7300; x < 7303; ++x) {
    for (uint32_t y = 11400; y < 11402; ++y) {
      TileCoverage t{{15, x, y}, (x - 7300) * 40, {}, false};
      t.navrank_histogram[3] = t.landmarks;
      t.usable = t.landmarks >= l.usable_count;
      l.tiles.push_back(t);
    }
  }
  const auto a = common::TileBounds({15, 7300, 11400}), b = common::TileBounds({15, 7302, 11401});
  l.corridor = {{a.min_lon + 1e-4, a.max_lat - 1e-4}, {b.max_lon - 1e-4, b.min_lat + 1e-4}};
  l.footprints = *FootprintsAlong(l.corridor, 300, 200, 500);
  EXPECT_TRUE(EstimateFootprintLandmarks(l.tiles, l.usable_count, &l.footprints).ok());
  return l;
}

int64_t FeatureCount(const std::string& path, const char* layer) {
  GDALAllRegister();
  auto* ds = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR, nullptr, nullptr, nullptr));
  if (!ds) return -1;
  OGRLayer* l = layer ? ds->GetLayerByName(layer) : ds->GetLayer(0);
  const int64_t n = l ? l->GetFeatureCount() : -1;
  GDALClose(ds);
  return n;
}

TEST(WriteCoverageVector, GeoPackageHoldsTheThreeLayers) {
  testing::TempDir dir;
  const auto l = SomeLayers();
  const std::string path = dir.Path("cov.gpkg");
  ASSERT_TRUE(WriteCoverageVector(path, l).ok());
  EXPECT_EQ(FeatureCount(path, "tiles"), 6);
  EXPECT_EQ(FeatureCount(path, "footprints"), static_cast<int64_t>(l.footprints.size()));
  EXPECT_EQ(FeatureCount(path, "corridor"), 1);
  // The tile's fields read back.
  auto* ds = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR, nullptr, nullptr, nullptr));
  ASSERT_NE(ds, nullptr);
  OGRLayer* tiles = ds->GetLayerByName("tiles");
  int64_t sum = 0, usable = 0;
  for (auto& f : *tiles) {
    sum += f->GetFieldAsInteger64("landmarks");
    usable += f->GetFieldAsInteger("usable");
    EXPECT_EQ(f->GetFieldAsInteger64("landmarks"), f->GetFieldAsInteger64("nr096_127"));
  }
  GDALClose(ds);
  EXPECT_EQ(sum, 2 * (0 + 40 + 80));
  EXPECT_EQ(usable, 2);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
}

TEST(WriteCoverageVector, GeoJsonPutsEachLayerInItsFileAndRefusesOtherNames) {
  testing::TempDir dir;
  const auto l = SomeLayers();
  ASSERT_TRUE(WriteCoverageVector(dir.Path("cov.geojson"), l).ok());
  EXPECT_EQ(FeatureCount(dir.Path("cov.geojson"), nullptr), 6);
  EXPECT_EQ(FeatureCount(dir.Path("cov.footprints.geojson"), nullptr),
            static_cast<int64_t>(l.footprints.size()));
  EXPECT_EQ(FeatureCount(dir.Path("cov.corridor.geojson"), nullptr), 1);
  const auto bad = WriteCoverageVector(dir.Path("cov.shp"), l);
  EXPECT_EQ(bad.code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find(".gpkg"), std::string::npos);
  EXPECT_FALSE(WriteCoverageVector(dir.Path("no/such/dir/c.gpkg"), l).ok());
}

TEST(RenderCoveragePng, ColoursTilesByUsableLandmarks) {
  testing::TempDir dir;
  const auto l = SomeLayers();
  const std::string path = dir.Path("cov.png");
  ASSERT_TRUE(RenderCoveragePng(path, l, "", 300).ok());
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  // 3 x 2 tiles at 100 px each, and the legend below.
  EXPECT_EQ(img.cols, 620);
  EXPECT_GT(img.rows, 200);
  // Sample the centre of the lower half of each column of tiles, off the corridor's diagonal.
  auto at = [&](int col) { return img.at<cv::Vec3b>(170, col * 100 + 20); };
  const cv::Vec3b empty = at(0), few = at(1), many = at(2);  // 0, 40, 80 landmarks
  EXPECT_EQ(empty[0], empty[2]) << "grey";
  EXPECT_GT(few[2], few[1] + 100) << "red: under the usable count";
  EXPECT_GT(many[1], many[2] + 100) << "green: usable";
  EXPECT_FALSE(RenderCoveragePng(path, CoverageLayers{}, "", 300).ok());
}

}  // namespace
}  // namespace navmark::plan
