#include "bench_texture.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <opencv2/imgproc.hpp>

namespace navmark::bench {

cv::Mat NoiseTexture(int width, int height, uint64_t seed) {
  cv::Mat acc(height, width, CV_32F, cv::Scalar(0));
  cv::RNG rng(seed);
  for (double sigma : {1.5, 4.0, 12.0, 40.0}) {
    cv::Mat n(height, width, CV_32F);
    rng.fill(n, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(n, n, {0, 0}, sigma);
    cv::normalize(n, n, -1, 1, cv::NORM_MINMAX);
    acc += n;
  }
  cv::Mat out;
  cv::normalize(acc, out, 0, 255, cv::NORM_MINMAX, CV_8U);
  return out;
}

bool WriteUtmGeoTiff(const std::string& path, const cv::Mat& grey, double gsd) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds =
      drv ? drv->Create(path.c_str(), grey.cols, grey.rows, 1, GDT_Byte, nullptr) : nullptr;
  if (!ds) return false;
  double gt[6] = {500000, gsd, 0, 5200000, 0, -gsd};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(32614);
  ds->SetSpatialRef(&srs);
  cv::Mat c = grey.isContinuous() ? grey : grey.clone();
  const bool ok = ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, c.cols, c.rows, c.data, c.cols,
                                                 c.rows, GDT_Byte, 0, 0) == CE_None;
  GDALClose(ds);
  return ok;
}

}  // namespace navmark::bench
