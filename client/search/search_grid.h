// The wide-area search grid (dissertation §4.2): Spherical Mercator tiles of one zoom covering
// the search extent, 3 sigma north and east of the INS position prior (eq. 81). The zoom is
// the finest whose tile edge still bounds the nominal nadir footprint of the camera, so one
// cell is about one image's worth of ground.
#pragma once

#include <cstdint>

#include "common/camera.h"
#include "common/status.h"
#include "common/tiles.h"

namespace navmark::client::search {

// Ground length (m) of a tile edge at zoom z and latitude (deg): 2 pi a cos(lat) / 2^z.
double TileEdgeMeters(int z, double lat_deg);

// §4.2: the longest edge of the nadir footprint (rays through the image corners onto the
// ground `height_above_terrain_m` below) and the finest zoom whose tile edge is at least that.
common::StatusOr<int> SearchZoom(const common::PinholeIntrinsics& camera,
                                 double height_above_terrain_m, double lat_deg);

class SearchGrid {
 public:
  // Tiles at `zoom` covering mean +/- `sigmas` standard deviations north and east (m).
  static common::StatusOr<SearchGrid> Around(double lat_deg, double lon_deg, double sigma_n_m,
                                             double sigma_e_m, int zoom, double sigmas = 3);

  int zoom() const { return zoom_; }
  int cols() const { return cols_; }  // west to east
  int rows() const { return rows_; }  // north to south
  int size() const { return cols_ * rows_; }
  // Cell index = row * cols + col.
  common::TileId Tile(int cell) const;
  common::LonLatBox Bounds(int cell) const;
  // The cell holding a point, or -1 outside the grid.
  int CellOf(double lat_deg, double lon_deg) const;
  // Mean ground size of a cell edge at the grid's centre (m).
  double cell_m() const { return cell_m_; }

 private:
  int zoom_ = 0;
  uint32_t x0_ = 0, y0_ = 0;
  int cols_ = 0, rows_ = 0;
  double cell_m_ = 0;
};

}  // namespace navmark::client::search
