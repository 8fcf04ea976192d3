#include "geodata/geoid.h"

#include <gtest/gtest.h>
#include <proj.h>

#include <cmath>
#include <random>

namespace navmark::geodata {
namespace {

TEST(GeoidGrid, MatchesProjVgridshiftOnTheSameGrid) {
  auto g = GeoidGrid::Load();
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  PJ_CONTEXT* ctx = proj_context_create();
  const std::string def = "+proj=vgridshift +grids=" + g->path() + " +multiplier=1";
  PJ* pj = proj_create(ctx, def.c_str());
  ASSERT_NE(pj, nullptr) << proj_context_errno_string(ctx, proj_context_errno(ctx));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> lon(-180, 180), lat(-89, 89);
  std::vector<std::pair<double, double>> pts = {{0, 0},       {-34.85, -8.0}, {-99.4, 47.2},
                                                {179.99, 10}, {-179.99, 10},  {0.07, 51.48}};
  for (int i = 0; i < 300; ++i) pts.emplace_back(lon(rng), lat(rng));
  for (const auto& [lo, la] : pts) {
    PJ_COORD c = proj_coord(lo * M_PI / 180, la * M_PI / 180, 0, 0);
    PJ_COORD r = proj_trans(pj, PJ_FWD, c);
    ASSERT_TRUE(std::isfinite(r.xyz.z)) << lo << " " << la;
    EXPECT_NEAR(g->Undulation(la, lo), r.xyz.z, 2e-3) << "lat " << la << " lon " << lo;
  }
  // Published EGM96 value at (0, 0): +17.16 m.
  EXPECT_NEAR(g->Undulation(0, 0), 17.16, 0.05);
  proj_destroy(pj);
  proj_context_destroy(ctx);
}

TEST(GeoidGrid, MissingFileIsAClearError) {
  auto g = GeoidGrid::Load("/nonexistent/egm.gtx");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("cannot open geoid grid"), std::string::npos);
}

}  // namespace
}  // namespace navmark::geodata
