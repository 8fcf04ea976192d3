#include "common/region.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "common/geodesy.h"

namespace navmark::common {
namespace {

// The definition, examined tile by tile over the whole grown box: what TilesAlongCorridor must
// equal however it cuts the work.
std::vector<TileId> ByDefinition(const std::vector<LonLat>& line, double width_m, int z) {
  LonLatBox box{180, 90, -180, -90};
  for (const auto& [lon, lat] : line) {
    box.min_lon = std::min(box.min_lon, lon), box.max_lon = std::max(box.max_lon, lon);
    box.min_lat = std::min(box.min_lat, lat), box.max_lat = std::max(box.max_lat, lat);
  }
  const double coslat = std::cos(DegToRad(std::max(std::abs(box.min_lat), std::abs(box.max_lat))));
  const double dlat = width_m / 2 / kMetresPerDegree,
               dlon = width_m / 2 / (kMetresPerDegree * std::max(coslat, 1e-6));
  auto all = TilesInBox(
      {box.min_lon - dlon, box.min_lat - dlat, box.max_lon + dlon, box.max_lat + dlat}, z);
  EXPECT_TRUE(all.ok());
  LocalNed ned(
      {DegToRad((box.min_lat + box.max_lat) / 2), DegToRad((box.min_lon + box.max_lon) / 2), 0});
  std::vector<Eigen::Vector2d> pts;
  for (const auto& [lon, lat] : line)
    pts.push_back(ned.ToNed({DegToRad(lat), DegToRad(lon), 0}).head<2>());
  std::vector<TileId> out;
  for (const auto& t : *all) {
    const auto b = TileBounds(t);
    const Eigen::Vector2d c =
        ned.ToNed({DegToRad((b.min_lat + b.max_lat) / 2), DegToRad((b.min_lon + b.max_lon) / 2), 0})
            .head<2>();
    const double half_diag =
        (ned.ToNed({DegToRad(b.max_lat), DegToRad(b.max_lon), 0}).head<2>() - c).norm();
    double best = 1e300;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      const Eigen::Vector2d d = pts[i + 1] - pts[i];
      const double s = std::clamp((c - pts[i]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (pts[i] + s * d - c).norm());
    }
    if (best <= width_m / 2 + half_diag) out.push_back(t);
  }
  return out;
}

TEST(Region, CorridorEqualsItsDefinitionOnRandomLines) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<LonLat> line;
    const int n = 2 + trial % 5;
    for (int i = 0; i < n; ++i) line.emplace_back(-99 + u(rng), 47 + u(rng));
    const double width = 200 + 300 * trial;
    const int z = 14 + trial % 3;
    auto got = TilesAlongCorridor(line, width, z);
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    const auto want = ByDefinition(line, width, z);
    ASSERT_EQ(got->size(), want.size()) << "trial " << trial;
    EXPECT_TRUE(std::equal(
        got->begin(), got->end(), want.begin(),
        [](const TileId& a, const TileId& b) { return a.z == b.z && a.x == b.x && a.y == b.y; }))
        << "trial " << trial;
  }
}

TEST(Region, PointsOffTheTilesAreInvalidArguments) {
  for (const LonLat& bad : {LonLat{-99, 1e10}, LonLat{540, 47}, LonLat{-99, -1e300},
                            LonLat{-99, 91}, LonLat{-180.5, 0}, LonLat{NAN, 0}}) {
    auto r = TilesAlongCorridor({{-99, 47}, bad}, 500, 15);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << bad.first << "," << bad.second;
    EXPECT_NE(r.status().message().find("corridor point 2"), std::string::npos)
        << r.status().message();
  }
  EXPECT_EQ(TilesInBox({-99, 47, -98, 91}, 15).status().code(), StatusCode::kInvalidArgument);
}

// The work is bounded before it starts, and cancellation stops it.
TEST(Region, HugeCorridorsAreRefusedAtOnceAndPlanningCanBeCancelled) {
  std::vector<LonLat> line;
  for (int i = 0; i < 20000; ++i) line.emplace_back(-100 + i * 1e-3, 40 + (i % 2) * 0.5);
  const auto t0 = std::chrono::steady_clock::now();
  auto r = TilesAlongCorridor(line, 500, 20);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted);
  EXPECT_LT(s, 2.0);
  PlanLimits limits;
  int polls = 0;
  limits.cancelled = [&] { return ++polls > 3; };
  auto c = TilesAlongCorridor({{-99, 47}, {-98, 47.5}}, 2000, 17, limits);
  EXPECT_EQ(c.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(polls, 4);
}

}  // namespace
}  // namespace navmark::common
