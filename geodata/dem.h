// A digital elevation model (heights above mean sea level, any CRS GDAL knows), sampled with
// bilinear interpolation. Reads only the window a batch of points needs, so memory stays
// bounded for a DEM of any size.
#pragma once

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::geodata {

class Dem {
 public:
  static common::StatusOr<std::unique_ptr<Dem>> Open(const std::string& path);

  // Heights (m, MSL) at (lon, lat) degrees. `valid[i]` is false where the DEM has no data
  // there; a point outside the DEM fails the whole call when `outside_is_error`, else is
  // marked invalid. Points within one DEM pixel beyond its edge take the edge value.
  common::Status Sample(const std::vector<double>& lon, const std::vector<double>& lat,
                        std::vector<double>* height, std::vector<bool>* valid,
                        bool outside_is_error) const;
  const std::string& path() const { return path_; }

 private:
  Dem() = default;
  std::string path_;
  std::unique_ptr<GDALDataset> ds_;
  double gt_[6] = {}, inv_gt_[6] = {};
  int width_ = 0, height_ = 0;
  bool has_nodata_ = false;
  double nodata_ = 0;
  std::unique_ptr<OGRCoordinateTransformation> from_wgs84_;
};

}  // namespace navmark::geodata
