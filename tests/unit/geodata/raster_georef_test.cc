#include "geodata/raster_georef.h"

#include <gdal_alg.h>
#include <gtest/gtest.h>

#include <GeographicLib/TransverseMercator.hpp>
#include <cmath>
#include <memory>

#include "support/raster_fixtures.h"

namespace navmark::geodata {
namespace {
using testing::GeoTiffSpec;

std::unique_ptr<GDALDataset> Open(const std::string& path) {
  return std::unique_ptr<GDALDataset>(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER, nullptr, nullptr, nullptr)));
}

std::string Write(const testing::TempDir& dir, const std::string& name, const GeoTiffSpec& spec) {
  const std::string p = dir.Path(name);
  EXPECT_TRUE(testing::WriteGeoTiff(p, testing::MakeTexture(200, 150, 1), spec));
  return p;
}

// Compares our pixel -> WGS-84 with GDAL's own generic transformer for the same dataset.
void ExpectMatchesGdal(GDALDataset& ds, int w = 200, int h = 150) {
  auto geo = RasterGeoreference::FromDataset(ds, "test raster");
  ASSERT_TRUE(geo.ok()) << geo.status().ToString();
  char** opts = CSLSetNameValue(nullptr, "DST_SRS", "EPSG:4326");
  void* tr = GDALCreateGenImgProjTransformer2(&ds, nullptr, opts);
  CSLDestroy(opts);
  ASSERT_NE(tr, nullptr);
  std::vector<double> x, y;
  for (double fx : {0.0, 0.0025, 0.08625, 0.5, 0.9975, 1.0}) {
    for (double fy : {0.0, 0.025, 0.5, 0.99667, 1.0}) x.push_back(fx * w), y.push_back(fy * h);
  }
  std::vector<double> gx(x), gy(y), gz(x.size(), 0.0);
  std::vector<int> ok(x.size());
  ASSERT_TRUE(GDALGenImgProjTransform(tr, FALSE, static_cast<int>(x.size()), gx.data(), gy.data(),
                                      gz.data(), ok.data()));
  GDALDestroyGenImgProjTransformer(tr);
  std::vector<double> ox(x), oy(y);
  ASSERT_TRUE(geo->PixelToLonLat(ox, oy).ok());
  for (size_t i = 0; i < x.size(); ++i) {
    ASSERT_TRUE(ok[i]);
    EXPECT_NEAR(ox[i], gx[i], 1e-7) << "pixel " << x[i] << "," << y[i];
    EXPECT_NEAR(oy[i], gy[i], 1e-7) << "pixel " << x[i] << "," << y[i];
  }
  // And back.
  std::vector<double> bx(ox), by(oy);
  ASSERT_TRUE(geo->LonLatToPixel(bx, by).ok());
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(bx[i], x[i], 1e-6);
    EXPECT_NEAR(by[i], y[i], 1e-6);
  }
}

class RasterGeoreferenceTest : public ::testing::Test {
 protected:
  void SetUp() override { GDALAllRegister(); }
  testing::TempDir dir_;
};

TEST_F(RasterGeoreferenceTest, UtmNorthUpMatchesGdal) {
  GeoTiffSpec s;
  s.geotransform = {600000, 5, 0, 5250000, 0, -5};
  auto ds = Open(Write(dir_, "utm.tif", s));
  ExpectMatchesGdal(*ds);
}

TEST_F(RasterGeoreferenceTest, RotatedGeotransformMatchesGdal) {
  const double t = 30.0 * M_PI / 180;
  GeoTiffSpec s;
  s.geotransform = {600000,  5 * std::cos(t), 5 * std::sin(t),
                    5250000, 5 * std::sin(t), -5 * std::cos(t)};
  auto ds = Open(Write(dir_, "rot.tif", s));
  ExpectMatchesGdal(*ds);
}

TEST_F(RasterGeoreferenceTest, GeographicCrsMatchesGdal) {
  GeoTiffSpec s;
  s.srs = "EPSG:4326";
  s.geotransform = {-99.5, 0.0001, 0, 47.3, 0, -0.0001};
  auto ds = Open(Write(dir_, "geo.tif", s));
  ExpectMatchesGdal(*ds);
}

TEST_F(RasterGeoreferenceTest, RealRotatedRasterFromDebianMatchesGdal) {
  // geomatrix.tif from Debian's r-cran-stars: a real GeoTIFF with a rotated geotransform
  // (scripts/fetch-sample-data.sh puts it in the sample-data folder).
  const std::string path = std::string(NAVMARK_SAMPLE_DATA_DIR) + "/geomatrix.tif";
  auto ds = Open(path);
  ASSERT_TRUE(ds) << path << " is missing: run scripts/fetch-sample-data.sh";
  double gt[6];
  ASSERT_EQ(ds->GetGeoTransform(gt), CE_None);
  ASSERT_TRUE(gt[2] != 0 || gt[4] != 0) << "expected a rotated geotransform";
  ExpectMatchesGdal(*ds, ds->GetRasterXSize(), ds->GetRasterYSize());
}

TEST_F(RasterGeoreferenceTest, OrientationOnGeographicGrid) {
  GeoTiffSpec s;
  s.srs = "EPSG:4326";
  s.geotransform = {-99.5, 0.0001, 0, 47.3, 0, -0.0001};
  auto ds = Open(Write(dir_, "geo.tif", s));
  auto geo = RasterGeoreference::FromDataset(*ds, "t");
  ASSERT_TRUE(geo.ok());
  std::vector<double> lon, lat, az;
  // Image angles: 0 = image right (east), 90 = image down (south), 270 = image up (north).
  ASSERT_TRUE(geo->PlaceKeypoints({100, 100, 100, 100}, {75, 75, 75, 75}, {0, 90, 180, 270}, &lon,
                                  &lat, &az)
                  .ok());
  EXPECT_NEAR(az[0], 90, 1e-3);
  EXPECT_NEAR(az[1], 180, 1e-3);
  EXPECT_NEAR(az[2], 270, 1e-3);
  EXPECT_NEAR(std::min(az[3], 360 - az[3]), 0, 1e-3);
}

TEST_F(RasterGeoreferenceTest, OrientationAccountsForRotationAndGridConvergence) {
  const double theta = 30.0;
  const double t = theta * M_PI / 180;
  GeoTiffSpec s;  // UTM 14N, 100 km east of the central meridian: convergence about 1 degree
  s.geotransform = {600000,  5 * std::cos(t), 5 * std::sin(t),
                    5250000, 5 * std::sin(t), -5 * std::cos(t)};
  auto ds = Open(Write(dir_, "rot.tif", s));
  auto geo = RasterGeoreference::FromDataset(*ds, "t");
  ASSERT_TRUE(geo.ok());
  std::vector<double> lon, lat, az;
  ASSERT_TRUE(geo->PlaceKeypoints({100, 100}, {75, 75}, {0, 90}, &lon, &lat, &az).ok());
  // Independent convergence: GeographicLib's UTM gamma is the true bearing of grid north.
  const double e = 600000 + 100 * 5 * std::cos(t) + 75 * 5 * std::sin(t) - 500000;
  const double n = 5250000 + 100 * 5 * std::sin(t) - 75 * 5 * std::cos(t);
  double la, lo, gamma, k;
  GeographicLib::TransverseMercator::UTM().Reverse(-99, e, n, la, lo, gamma, k);
  EXPECT_GT(gamma, 0.5);
  EXPECT_NEAR(lat[0], la, 1e-9);
  EXPECT_NEAR(lon[0], lo, 1e-9);
  // Image x points 30 degrees north of grid east (grid azimuth 60); image y grid azimuth 150.
  EXPECT_NEAR(az[0], 90 - theta + gamma, 1e-4);
  EXPECT_NEAR(az[1], 180 - theta + gamma, 1e-4);
  // GSD: 5 m of grid is 5 / k m on the ground.
  auto gsd = geo->GsdAt(100, 75);
  ASSERT_TRUE(gsd.ok());
  EXPECT_NEAR(*gsd, 5 / k, 1e-4);
}

TEST_F(RasterGeoreferenceTest, RefusesRasterWithoutGeoreference) {
  GeoTiffSpec s;
  s.with_geotransform = false;
  s.srs = "";
  auto ds = Open(Write(dir_, "plain.tif", s));
  auto geo = RasterGeoreference::FromDataset(*ds, "'plain.tif'");
  ASSERT_FALSE(geo.ok());
  EXPECT_EQ(geo.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(geo.status().message().find("no georeference"), std::string::npos);
}

TEST_F(RasterGeoreferenceTest, RefusesRasterWithoutCrs) {
  GeoTiffSpec s;
  s.geotransform = {600000, 5, 0, 5250000, 0, -5};
  s.srs = "";
  auto ds = Open(Write(dir_, "nocrs.tif", s));
  auto geo = RasterGeoreference::FromDataset(*ds, "'nocrs.tif'");
  ASSERT_FALSE(geo.ok());
  EXPECT_NE(geo.status().message().find("no coordinate reference system"), std::string::npos);
}

TEST_F(RasterGeoreferenceTest, RefusesCrsUnrelatedToWgs84) {
  GeoTiffSpec s;
  s.geotransform = {1000, 1, 0, 2000, 0, -1};
  s.srs = R"(LOCAL_CS["factory floor",UNIT["metre",1],AXIS["X",EAST],AXIS["Y",NORTH]])";
  auto ds = Open(Write(dir_, "local.tif", s));
  auto geo = RasterGeoreference::FromDataset(*ds, "'local.tif'");
  ASSERT_FALSE(geo.ok());
  EXPECT_NE(geo.status().message().find("WGS-84"), std::string::npos) << geo.status().message();
}

}  // namespace
}  // namespace navmark::geodata
