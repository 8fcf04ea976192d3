#include "geodata/dem.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

#include "support/raster_fixtures.h"

namespace navmark::geodata {
namespace {

// A DEM whose heights are a plane in lon/lat: bilinear interpolation reproduces it exactly.
double Plane(double lon, double lat) { return 100 + 1000 * (lon + 35) + 500 * (lat + 8); }

class DemTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cv::Mat z(100, 120, CV_32F);
    for (int r = 0; r < z.rows; ++r) {
      for (int c = 0; c < z.cols; ++c) {
        z.at<float>(r, c) =
            static_cast<float>(Plane(-35 + (c + 0.5) * 0.001, -8 - (r + 0.5) * 0.001));
      }
    }
    z.at<float>(50, 60) = -9999;  // a hole
    testing::GeoTiffSpec s;
    s.srs = "EPSG:4326";
    s.geotransform = {-35, 0.001, 0, -8, 0, -0.001};
    s.has_nodata = true;
    s.nodata = -9999;
    path_ = dir_.Path("dem.tif");
    ASSERT_TRUE(testing::WriteGeoTiff(path_, z, s));
  }
  testing::TempDir dir_;
  std::string path_;
};

TEST_F(DemTest, BilinearSamplesReproduceAPlane) {
  auto dem = Dem::Open(path_);
  ASSERT_TRUE(dem.ok()) << dem.status().ToString();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> lon(-34.99, -34.95), lat(-8.09, -8.06);
  std::vector<double> lo, la, h;
  std::vector<bool> valid;
  for (int i = 0; i < 500; ++i) lo.push_back(lon(rng)), la.push_back(lat(rng));
  ASSERT_TRUE((*dem)->Sample(lo, la, &h, &valid, true).ok());
  for (size_t i = 0; i < lo.size(); ++i) {
    ASSERT_TRUE(valid[i]);
    EXPECT_NEAR(h[i], Plane(lo[i], la[i]), 2e-3);  // float32 storage
  }
}

TEST_F(DemTest, NoDataIsInvalidAndOutsideIsAnError) {
  auto dem = Dem::Open(path_);
  ASSERT_TRUE(dem.ok());
  std::vector<double> h;
  std::vector<bool> valid;
  ASSERT_TRUE((*dem)->Sample({-35 + 60.5 * 0.001}, {-8 - 50.5 * 0.001}, &h, &valid, true).ok());
  EXPECT_FALSE(valid[0]);
  auto s = (*dem)->Sample({-34.5}, {-8.05}, &h, &valid, true);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("does not cover"), std::string::npos);
  ASSERT_TRUE((*dem)->Sample({-34.5}, {-8.05}, &h, &valid, false).ok());
  EXPECT_FALSE(valid[0]);
}

TEST_F(DemTest, OpenRefusesNonRaster) {
  const std::string bad = dir_.Path("bad.tif");
  FILE* f = std::fopen(bad.c_str(), "wb");
  std::fputs("not a raster", f);
  std::fclose(f);
  auto dem = Dem::Open(bad);
  ASSERT_FALSE(dem.ok());
  EXPECT_NE(dem.status().message().find("cannot open DEM"), std::string::npos);
}

}  // namespace
}  // namespace navmark::geodata
