#include "common/geodesy.h"

#include <gtest/gtest.h>

namespace navmark::common {
namespace {

TEST(Geodesy, EcefOfKnownPoints) {
  const Eigen::Vector3d e = GeodeticToEcef({0, 0, 0});
  EXPECT_NEAR(e.x(), 6378137.0, 1e-6);  // WGS-84 semi-major axis
  EXPECT_NEAR(e.y(), 0, 1e-6);
  const Eigen::Vector3d p = GeodeticToEcef({DegToRad(90), 0, 0});
  EXPECT_NEAR(p.z(), 6356752.314245, 1e-5);  // semi-minor axis
}

TEST(Geodesy, EcefRoundTrip) {
  const Geodetic g{DegToRad(47.2), DegToRad(-99.4), 612.5};
  const Geodetic back = EcefToGeodetic(GeodeticToEcef(g));
  EXPECT_NEAR(back.lat, g.lat, 1e-12);
  EXPECT_NEAR(back.lon, g.lon, 1e-12);
  EXPECT_NEAR(back.height, g.height, 1e-6);
}

TEST(LocalNed, AxesPointNorthEastDown) {
  const Geodetic o{DegToRad(-8.0), DegToRad(-34.9), 20};
  LocalNed ned(o);
  const Eigen::Vector3d up = ned.ToNed({o.lat, o.lon, o.height + 100});
  EXPECT_NEAR(up.z(), -100, 1e-6);
  EXPECT_NEAR(up.head<2>().norm(), 0, 1e-6);
  const Eigen::Vector3d north = ned.ToNed({o.lat + DegToRad(0.001), o.lon, o.height});
  EXPECT_GT(north.x(), 110);
  EXPECT_NEAR(north.y(), 0, 1e-6);
  const Eigen::Vector3d east = ned.ToNed({o.lat, o.lon + DegToRad(0.001), o.height});
  EXPECT_GT(east.y(), 100);
  EXPECT_NEAR(east.x(), 0, 1e-3);
  const Geodetic back = ned.FromNed(Eigen::Vector3d(1500, -700, 30));
  const Eigen::Vector3d again = ned.ToNed(back);
  EXPECT_NEAR((again - Eigen::Vector3d(1500, -700, 30)).norm(), 0, 1e-6);
}

TEST(GeodesicInverse, MeridianDegreeAndAzimuths) {
  // One degree of latitude at the equator: 110574.389 m on WGS-84.
  auto g = GeodesicInverse(0, 0, DegToRad(1), 0);
  EXPECT_NEAR(g.distance_m, 110574.389, 1e-2);
  EXPECT_NEAR(g.azimuth1, 0, 1e-12);
  auto e = GeodesicInverse(0, 0, 0, DegToRad(0.01));
  EXPECT_NEAR(RadToDeg(e.azimuth1), 90, 1e-9);
}

}  // namespace
}  // namespace navmark::common
