// The tile maths checked against PROJ's Web Mercator (a ground-side test: the aircraft build
// has no PROJ, and tiles_test.cc checks the rest without it).
#include <gtest/gtest.h>
#include <proj.h>

#include <cmath>
#include <numbers>
#include <random>

#include "common/tiles.h"

namespace navmark::common {
namespace {

TEST(TileForLonLat, AgreesWithProjWebMercator) {
  // Independent path: PROJ's EPSG:3857 easting/northing, then the tile grid of the square.
  PJ_CONTEXT* ctx = proj_context_create();
  PJ* pj = proj_create_crs_to_crs(ctx, "EPSG:4326", "EPSG:3857", nullptr);
  ASSERT_NE(pj, nullptr);
  PJ* norm = proj_normalize_for_visualization(ctx, pj);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lon(-179.9, 179.9), lat(-85.0, 85.0);
  const double half = 20037508.342789244;  // pi * 6378137
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const double lo = lon(rng), la = lat(rng);
    const int z = 1 + i % 20;
    PJ_COORD c = proj_coord(lo, la, 0, 0);
    PJ_COORD m = proj_trans(norm, PJ_FWD, c);
    const double n = std::ldexp(1.0, z);
    const double fx = (m.xy.x + half) / (2 * half) * n, fy = (half - m.xy.y) / (2 * half) * n;
    // Skip points within 1e-9 tile of an edge, where rounding may pick either side.
    if (std::abs(fx - std::round(fx)) < 1e-9 || std::abs(fy - std::round(fy)) < 1e-9) continue;
    auto t = TileForLonLat(lo, la, z);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t->x, static_cast<uint32_t>(std::floor(fx))) << lo << " " << la << " z" << z;
    EXPECT_EQ(t->y, static_cast<uint32_t>(std::floor(fy))) << lo << " " << la << " z" << z;
    ++checked;
  }
  EXPECT_GT(checked, 1900);
  proj_destroy(norm);
  proj_destroy(pj);
  proj_context_destroy(ctx);
}

}  // namespace
}  // namespace navmark::common
