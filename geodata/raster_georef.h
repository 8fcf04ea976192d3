// The georeference of a raster (§3.4.1, eq. 70-73): its affine geotransform (any rotation)
// composed with the projection of its CRS, mapping pixel coordinates to WGS-84 and back.
// Pixel coordinates follow GDAL: (0, 0) is the upper-left corner of the first pixel, so the
// centre of pixel (i, j) is (i + 0.5, j + 0.5).
#pragma once

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"

namespace navmark::geodata {

class RasterGeoreference {
 public:
  // Fails with a message a person can act on when the dataset has no geotransform, only GCPs,
  // no CRS, or a CRS that PROJ cannot relate to WGS-84.
  static common::StatusOr<RasterGeoreference> FromDataset(GDALDataset& ds, const std::string& what);

  // In place: pixel (x, y) -> (lon, lat) in degrees. Fails if any point cannot be transformed.
  common::Status PixelToLonLat(std::vector<double>& x, std::vector<double>& y) const;
  // In place: (lon, lat) degrees -> pixel coordinates.
  common::Status LonLatToPixel(std::vector<double>& x, std::vector<double>& y) const;

  // Places keypoints on WGS-84: pixel positions (GDAL convention) and image angles (degrees
  // clockwise from the image x axis, y down, as OpenCV reports them) become (lon, lat) degrees
  // and an azimuth in degrees clockwise from true north, in [0, 360). The azimuth is measured
  // as the geodesic azimuth towards a point one pixel along the keypoint's direction, so a
  // rotated geotransform and the grid convergence of a projected CRS are both accounted for.
  common::Status PlaceKeypoints(const std::vector<double>& px, const std::vector<double>& py,
                                const std::vector<double>& angle_deg, std::vector<double>* lon,
                                std::vector<double>* lat, std::vector<double>* azimuth_deg) const;

  // Ground sample distance (m) near pixel (x, y): the geometric mean of the geodesic lengths of
  // one pixel step along the image rows and columns.
  common::StatusOr<double> GsdAt(double x, double y) const;

  // The image outline in (lon, lat) degrees, `per_edge` points per edge, closed.
  common::StatusOr<std::vector<std::pair<double, double>>> Footprint(int per_edge) const;

  int width() const { return width_; }
  int height() const { return height_; }
  const std::array<double, 6>& geotransform() const { return gt_; }
  std::string crs_name() const;
  std::string crs_wkt() const;

 private:
  RasterGeoreference() = default;
  int width_ = 0, height_ = 0;
  std::array<double, 6> gt_{}, inv_gt_{};
  std::shared_ptr<OGRSpatialReference> srs_;
  std::shared_ptr<OGRCoordinateTransformation> to_wgs84_, from_wgs84_;
};

// A WGS-84 (lon, lat order) spatial reference.
OGRSpatialReference Wgs84LonLat();

}  // namespace navmark::geodata
