// The ground the simulated camera sees: a height field of ellipsoidal heights over WGS-84,
// either a stated plane (a constant height above mean sea level plus the EGM96 undulation,
// eq. 74) or a DEM resampled once onto a geographic grid. Rays are cast against it exactly
// (§2.4.3, eq. 52-54 generalised from a plane to a height field).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/geodesy.h"
#include "common/status.h"

namespace navmark::geodata {
class GeoidGrid;
}

namespace navmark::sim {

class Terrain {
 public:
  virtual ~Terrain() = default;
  // Ellipsoidal height (m) at (lat, lon) in degrees; NaN where the terrain has no data.
  virtual double HeightAt(double lat_deg, double lon_deg) const = 0;
  // Bounds of HeightAt over the terrain (m), used to bracket rays.
  virtual double MinHeight() const = 0;
  virtual double MaxHeight() const = 0;
  // Horizontal spacing (m) of the height samples; infinity for a plane.
  virtual double SpacingM() const = 0;
  // What it is, for flight.json and logs.
  virtual std::string Describe() const = 0;

  // First intersection of the ray origin + d * direction (ECEF, direction unit length) with
  // the terrain, or nullopt if it misses or meets terrain without data. Solves
  // h(origin + d dir) = HeightAt(...) to 0.1 mm by marching at the sample spacing (so the
  // first, visible surface is found) and then regula falsi.
  std::optional<common::Geodetic> Intersect(const Eigen::Vector3d& origin_ecef,
                                            const Eigen::Vector3d& direction_ecef) const;
};

// A horizontal plane at a mean-sea-level height: the honest assumption over flat ground
// without a DEM (e.g. the NAIP prairie).
class PlaneTerrain : public Terrain {
 public:
  // The geoid is shared so several terrains can use one loaded grid.
  PlaneTerrain(double msl_height_m, std::shared_ptr<const geodata::GeoidGrid> geoid);
  double HeightAt(double lat_deg, double lon_deg) const override;
  double MinHeight() const override { return msl_ - 110; }  // EGM96 spans -107..+86 m
  double MaxHeight() const override { return msl_ + 90; }
  double SpacingM() const override;
  std::string Describe() const override;
  double msl_height() const { return msl_; }

 private:
  double msl_;
  std::shared_ptr<const geodata::GeoidGrid> geoid_;
};

// A DEM (MSL heights, any CRS GDAL reads) resampled bilinearly onto a regular latitude /
// longitude grid at about its own spacing, with the geoid added, so that the ray caster needs
// no map projection per step.
class GridTerrain : public Terrain {
 public:
  static common::StatusOr<std::unique_ptr<GridTerrain>> FromDem(
      const std::string& dem_path, std::shared_ptr<const geodata::GeoidGrid> geoid);
  double HeightAt(double lat_deg, double lon_deg) const override;
  double MinHeight() const override { return min_h_; }
  double MaxHeight() const override { return max_h_; }
  double SpacingM() const override { return spacing_m_; }
  std::string Describe() const override;

 private:
  GridTerrain() = default;
  std::string path_;
  double lat0_ = 0, lon0_ = 0, dlat_ = 0, dlon_ = 0;  // node (0, 0) and steps, degrees
  int rows_ = 0, cols_ = 0;
  std::vector<float> h_;  // row-major, NaN = no data
  double min_h_ = 0, max_h_ = 0, spacing_m_ = 0;
};

// Loads the EGM96 grid (PROJ's data) once; a clear error when the package is missing.
common::StatusOr<std::shared_ptr<const geodata::GeoidGrid>> LoadGeoid();

}  // namespace navmark::sim
