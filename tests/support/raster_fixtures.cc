#include "support/raster_fixtures.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <vector>

namespace navmark::testing {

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

}  // namespace navmark::testing
