// The geodesy every part of NavMark shares (dissertation §2.2): WGS-84 geodetic <-> ECEF,
// local NED about an origin, geodesic distance and azimuth. Thin, typed wrappers over
// GeographicLib (Karney 2013, "Algorithms for geodesics"); angles in radians, lengths in metres.
#pragma once

#include <Eigen/Core>

namespace navmark::common {

// WGS-84 geodetic position: latitude and longitude in radians, height above the ellipsoid (m).
struct Geodetic {
  double lat = 0;
  double lon = 0;
  double height = 0;
};

double DegToRad(double deg);
double RadToDeg(double rad);

// Metres per degree of latitude (111,320 m: WGS-84's equatorial circumference / 360), and of
// longitude times cos(latitude): for sizing boxes, extents and grids, never for positions,
// which go through the ellipsoid below.
inline constexpr double kMetresPerDegree = 111320.0;

Eigen::Vector3d GeodeticToEcef(const Geodetic& p);
Geodetic EcefToGeodetic(const Eigen::Vector3d& ecef);

// North-east-down frame tangent to the ellipsoid at an origin.
class LocalNed {
 public:
  explicit LocalNed(const Geodetic& origin);
  Eigen::Vector3d ToNed(const Geodetic& p) const;
  Geodetic FromNed(const Eigen::Vector3d& ned) const;
  // Rotation from ECEF to this NED frame (R_ecef_ned applied to ECEF vectors gives NED).
  const Eigen::Matrix3d& RotationEcefToNed() const { return R_ecef_ned_; }

 private:
  Geodetic origin_;
  Eigen::Vector3d origin_ecef_;
  Eigen::Matrix3d R_ecef_ned_;
};

// The horizontal distance (m) from `a` to `b`, north and east in a's local NED frame.
double HorizontalDistance(const Geodetic& a, const Geodetic& b);

// Geodesic (shortest path on the ellipsoid) between two points.
struct GeodesicLine {
  double distance_m = 0;
  double azimuth1 = 0;  // at the first point, radians clockwise from true north
  double azimuth2 = 0;  // at the second point
};
GeodesicLine GeodesicInverse(double lat1, double lon1, double lat2, double lon2);

}  // namespace navmark::common
