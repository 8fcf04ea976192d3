// The world generator: a georeferenced raster of the asked size and resolution, fully covered,
// reproducible from its seed, and without two places that share their pixels.
#include "sim/world.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "digest/sha256.h"
#include "sim/orthoimage.h"
#include "support/raster_fixtures.h"

namespace navmark::sim {
namespace {

std::string Source(const testing::TempDir& dir, const std::string& name, uint64_t seed) {
  // Two bands of texture at 2 m in UTM 14N.
  cv::Mat a = testing::MakeTexture(700, 600, seed), b = testing::MakeTexture(700, 600, seed + 9);
  cv::Mat two;
  cv::merge(std::vector<cv::Mat>{a, b}, two);
  testing::GeoTiffSpec spec;
  spec.geotransform = {600000, 2, 0, 5200000, 0, -2};
  const std::string p = dir.Path(name);
  EXPECT_TRUE(testing::WriteGeoTiff(p, two, spec));
  return p;
}

cv::Mat ReadAll(const std::string& path) {
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  cv::Mat m(ds->GetRasterYSize(), ds->GetRasterXSize(), CV_8U);
  EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, m.cols, m.rows, m.data, m.cols, m.rows,
                                           GDT_Byte, 0, 0),
            CE_None);
  GDALClose(ds);
  return m;
}

WorldOptions Small(const testing::TempDir& dir) {
  return {.sources = {Source(dir, "a.tif", 1), Source(dir, "b.tif", 2)},
          .center_lat_deg = 46.9,
          .center_lon_deg = -97.7,
          .width_km = 3,
          .height_km = 2.5,
          .gsd_m = 2.5,
          .patch_m = 300,
          .out = dir.Path("world.tif")};
}

TEST(World, GeoreferencedCoveredAndReproducible) {
  testing::TempDir dir;
  WorldOptions o = Small(dir);
  auto rep = MakeWorld(o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_EQ(rep->width, 1200);
  EXPECT_EQ(rep->height, 1000);
  EXPECT_EQ(rep->crs, "EPSG:32614");
  auto world = Orthoimage::Open(o.out);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  EXPECT_NEAR((*world)->gsd_m(), 2.5, 0.01);
  auto centre = (*world)->LatLonOf(600 - 0.5, 500 - 0.5);
  ASSERT_TRUE(centre.ok());
  EXPECT_NEAR(centre->x(), 46.9, 1e-6);
  EXPECT_NEAR(centre->y(), -97.7, 1e-6);
  const cv::Mat img = ReadAll(o.out);
  // Texture everywhere: no empty (black) pixels, and detail in every 100 px block.
  EXPECT_EQ(cv::countNonZero(img == 0), 0);
  for (int y = 0; y + 100 <= img.rows; y += 100) {
    for (int x = 0; x + 100 <= img.cols; x += 100) {
      cv::Scalar mean, sd;
      cv::meanStdDev(img(cv::Rect(x, y, 100, 100)), mean, sd);
      EXPECT_GT(sd[0], 3) << "flat block at " << x << "," << y;
    }
  }
  // Same seed, same world; another seed, another world.
  const auto sha1 = digest::Sha256File(o.out);
  o.overwrite = true;
  ASSERT_TRUE(MakeWorld(o).ok());
  EXPECT_EQ(*digest::Sha256File(o.out), *sha1);
  o.seed = 2;
  ASSERT_TRUE(MakeWorld(o).ok());
  EXPECT_NE(*digest::Sha256File(o.out), *sha1);
  // Only the world itself is left in the folder (no partial files).
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 3);
}

TEST(World, NoTwoPlacesShareTheirPixels) {
  testing::TempDir dir;
  WorldOptions o = Small(dir);
  // Few sources, small patches: the same source ground is reused many times over.
  o.sources.resize(1);
  ASSERT_TRUE(MakeWorld(o).ok());
  const cv::Mat img = ReadAll(o.out);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> ux(0, img.cols - 48), uy(0, img.rows - 48);
  std::vector<cv::Point> at;
  for (int i = 0; i < 150; ++i) at.emplace_back(ux(rng), uy(rng));
  double worst = -1;
  for (size_t i = 0; i < at.size(); ++i) {
    // Search a 48 px window of place i over a 200 px neighbourhood of every other place j
    // (so that a shifted copy would be found), skipping places that overlap.
    const cv::Mat tmpl = img(cv::Rect(at[i], cv::Size(48, 48)));
    for (size_t j = i + 1; j < at.size(); j += 7) {
      if (std::abs(at[i].x - at[j].x) < 300 && std::abs(at[i].y - at[j].y) < 300) continue;
      const cv::Rect area = cv::Rect(at[j] - cv::Point(76, 76), cv::Size(200, 200)) &
                            cv::Rect(0, 0, img.cols, img.rows);
      cv::Mat score;
      cv::matchTemplate(img(area), tmpl, score, cv::TM_CCOEFF_NORMED);
      double mx;
      cv::minMaxLoc(score, nullptr, &mx);
      worst = std::max(worst, mx);
    }
  }
  // Identical pixels would correlate at 1; real texture elsewhere stays well below.
  EXPECT_LT(worst, 0.9);
}

TEST(World, RefusesBadInputWithoutWriting) {
  testing::TempDir dir;
  WorldOptions o = Small(dir);
  o.patch_m = 5000;  // larger than the 1.4 km sources
  auto r = MakeWorld(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("too small"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(o.out));
  o = Small(dir);
  o.sources = {dir.Path("missing.tif")};
  EXPECT_FALSE(MakeWorld(o).ok());
  o = Small(dir);
  ASSERT_TRUE(MakeWorld(o).ok());
  EXPECT_EQ(MakeWorld(o).status().code(), common::StatusCode::kFailedPrecondition);  // exists
}

}  // namespace
}  // namespace navmark::sim
