#include "common/geodesy.h"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>
#include <cmath>
#include <numbers>

namespace navmark::common {

double DegToRad(double deg) { return deg * std::numbers::pi / 180.0; }
double RadToDeg(double rad) { return rad * 180.0 / std::numbers::pi; }

Eigen::Vector3d GeodeticToEcef(const Geodetic& p) {
  Eigen::Vector3d out;
  GeographicLib::Geocentric::WGS84().Forward(RadToDeg(p.lat), RadToDeg(p.lon), p.height, out.x(),
                                             out.y(), out.z());
  return out;
}

Geodetic EcefToGeodetic(const Eigen::Vector3d& e) {
  double lat, lon, h;
  GeographicLib::Geocentric::WGS84().Reverse(e.x(), e.y(), e.z(), lat, lon, h);
  return Geodetic{DegToRad(lat), DegToRad(lon), h};
}

LocalNed::LocalNed(const Geodetic& origin) : origin_(origin) {
  origin_ecef_ = GeodeticToEcef(origin);
  const double sl = std::sin(origin.lat), cl = std::cos(origin.lat);
  const double so = std::sin(origin.lon), co = std::cos(origin.lon);
  // Rows: north, east, down unit vectors expressed in ECEF (§2.2).
  R_ecef_ned_ << -sl * co, -sl * so, cl,  //
      -so, co, 0.0,                       //
      -cl * co, -cl * so, -sl;
}

Eigen::Vector3d LocalNed::ToNed(const Geodetic& p) const {
  return R_ecef_ned_ * (GeodeticToEcef(p) - origin_ecef_);
}

Geodetic LocalNed::FromNed(const Eigen::Vector3d& ned) const {
  return EcefToGeodetic(origin_ecef_ + R_ecef_ned_.transpose() * ned);
}

GeodesicLine GeodesicInverse(double lat1, double lon1, double lat2, double lon2) {
  GeodesicLine g;
  double azi1, azi2;
  GeographicLib::Geodesic::WGS84().Inverse(RadToDeg(lat1), RadToDeg(lon1), RadToDeg(lat2),
                                           RadToDeg(lon2), g.distance_m, azi1, azi2);
  g.azimuth1 = DegToRad(azi1);
  g.azimuth2 = DegToRad(azi2);
  return g;
}

double HorizontalDistance(const Geodetic& a, const Geodetic& b) {
  return LocalNed(a).ToNed(b).head<2>().norm();
}

}  // namespace navmark::common
