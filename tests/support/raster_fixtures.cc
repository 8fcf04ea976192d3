#include "support/raster_fixtures.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace navmark::testing {

cv::Mat MakeTexture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(height, width, CV_32F, cv::Scalar(0));
  for (double sigma : {1.5, 4.0, 12.0}) {
    cv::Mat noise(height, width, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma);
    cv::normalize(noise, noise, -1.0, 1.0, cv::NORM_MINMAX);
    acc += noise * 40.0;
  }
  acc += 128.0;
  cv::Mat img;
  acc.convertTo(img, CV_8U);
  const int shapes = width * height / 4000;
  for (int i = 0; i < shapes; ++i) {
    cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const int r = rng.uniform(3, 18);
    const int v = rng.uniform(0, 256);
    if (rng.uniform(0, 2)) {
      cv::circle(img, c, r, cv::Scalar(v), cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(img, c, c + cv::Point(r, rng.uniform(3, 18)), cv::Scalar(v), cv::FILLED);
    }
  }
  return img;
}

bool WriteGeoTiff(const std::string& path, const cv::Mat& image, const GeoTiffSpec& spec) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) return false;
  const int bands = image.channels();
  const GDALDataType type = image.depth() == CV_32F ? GDT_Float32 : GDT_Byte;
  GDALDataset* ds = drv->Create(path.c_str(), image.cols, image.rows, bands, type, nullptr);
  if (!ds) return false;
  if (spec.with_geotransform) {
    std::array<double, 6> gt = spec.geotransform;
    ds->SetGeoTransform(gt.data());
  }
  if (!spec.srs.empty()) {
    OGRSpatialReference srs;
    if (srs.SetFromUserInput(spec.srs.c_str()) != OGRERR_NONE) {
      GDALClose(ds);
      return false;
    }
    ds->SetSpatialRef(&srs);
  }
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  bool ok = true;
  for (int b = 0; b < bands; ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b + 1);
    if (spec.has_nodata) band->SetNoDataValue(spec.nodata);
    if (bands == 3)
      band->SetColorInterpretation(b == 0 ? GCI_RedBand : b == 1 ? GCI_GreenBand : GCI_BlueBand);
    cv::Mat plane = planes[b].isContinuous() ? planes[b] : planes[b].clone();
    ok &= band->RasterIO(GF_Write, 0, 0, image.cols, image.rows, plane.data, image.cols, image.rows,
                         type, 0, 0) == CE_None;
  }
  GDALClose(ds);
  return ok;
}

TempDir::TempDir() {
  char tmpl[] = "/tmp/navmark-test-data-XXXXXX";
  dir_ = mkdtemp(tmpl) ? tmpl : "/tmp";
}

TempDir::~TempDir() {
  std::error_code ec;
  if (dir_ != "/tmp") std::filesystem::remove_all(dir_, ec);
}

}  // namespace navmark::testing
