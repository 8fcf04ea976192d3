// Geoid undulation N (m): ellipsoidal height = orthometric (MSL) height + N (eq. 74). Reads a
// global geoid grid GDAL can open (default: EGM96 at 15', `egm96_15.gtx` from PROJ's data)
// into memory and interpolates bilinearly, as PROJ's vgridshift does with the same grid.
#pragma once

#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::geodata {

class GeoidGrid {
 public:
  // Loads `path`, or with an empty path the EGM96 grid from PROJ's search path.
  static common::StatusOr<GeoidGrid> Load(const std::string& path = "");
  // Where Load("") looks for the EGM96 grid; empty when not found.
  static std::string FindDefaultEgm96();

  // Undulation at (lat, lon) in degrees. Longitude wraps; latitude is clamped to the grid.
  double Undulation(double lat_deg, double lon_deg) const;
  const std::string& path() const { return path_; }

 private:
  GeoidGrid() = default;
  double At(int col, int row) const;
  std::string path_;
  int width_ = 0, height_ = 0;
  double gt_[6] = {};
  bool wraps_ = false;  // the grid spans 360 degrees of longitude
  std::vector<float> data_;
};

}  // namespace navmark::geodata
