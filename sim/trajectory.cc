#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "common/camera_pose.h"
#include "common/number_text.h"

namespace navmark::sim {
namespace {

constexpr double kG = 9.80665;
Eigen::Vector2d Dir(double heading) { return {std::cos(heading), std::sin(heading)}; }
double HeadingOf(const Eigen::Vector2d& v) { return std::atan2(v.y(), v.x()); }

}  // namespace

double FlightProfile::TurnRadius() const {
  return speed_mps * speed_mps / (kG * std::tan(max_bank_rad));
}

PathTrajectory::PathTrajectory(const common::Geodetic& origin, const FlightProfile& profile)
    : plane_(common::Geodetic{origin.lat, origin.lon, 0}), profile_(profile) {}

void PathTrajectory::AddLine(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const double len = (to - from).norm();
  if (len < 1e-9) return;
  starts_.push_back(total_length_);
  segments_.push_back({from, HeadingOf(to - from), len, 0, 0});
  total_length_ += len;
}

void PathTrajectory::AddArc(const Eigen::Vector2d& from, double heading, double radius, int turn,
                            double sweep) {
  if (sweep < 1e-12) return;
  starts_.push_back(total_length_);
  segments_.push_back({from, heading, radius * sweep, radius, turn});
  total_length_ += radius * sweep;
}

Eigen::Vector2d PathTrajectory::PointAt(double s, double* heading, double* roll) const {
  s = std::clamp(s, 0.0, total_length_);
  size_t i = std::upper_bound(starts_.begin(), starts_.end(), s) - starts_.begin();
  i = i == 0 ? 0 : i - 1;
  const Segment& g = segments_[i];
  const double d = std::min(s - starts_[i], g.length);
  if (g.radius == 0) {
    *heading = g.heading;
    *roll = 0;
    return g.start + d * Dir(g.heading);
  }
  // Towards the centre: right of the track for a right turn.
  auto normal = [&](double h) -> Eigen::Vector2d {
    return double(g.turn) * Eigen::Vector2d(-std::sin(h), std::cos(h));
  };
  const Eigen::Vector2d centre = g.start + g.radius * normal(g.heading);
  const double h = g.heading + g.turn * d / g.radius;
  *heading = h;
  *roll = g.turn * std::atan(profile_.speed_mps * profile_.speed_mps / (kG * g.radius));
  return centre - g.radius * normal(h);
}

TrajectorySample PathTrajectory::At(double t) const {
  TrajectorySample out;
  out.t = t;
  const double s = t * profile_.speed_mps;
  double heading, roll;
  const Eigen::Vector2d p = PointAt(s, &heading, &roll);
  out.position = plane_.FromNed({p.x(), p.y(), 0});
  out.position.height = profile_.height_m;
  // The track direction in the local NED at the aircraft (the tangent plane's north differs
  // from local north by the meridian convergence away from the origin).
  const Eigen::Vector3d dir_plane(std::cos(heading), std::sin(heading), 0);
  const Eigen::Vector3d dir_ecef = plane_.RotationEcefToNed().transpose() * dir_plane;
  Eigen::Vector3d dir_ned = common::EcefToNedAt(out.position) * dir_ecef;
  dir_ned.z() = 0;
  dir_ned.normalize();
  out.velocity_ned = profile_.speed_mps * dir_ned;
  out.attitude = {roll, 0.0, std::atan2(dir_ned.y(), dir_ned.x())};
  return out;
}

common::StatusOr<std::unique_ptr<PathTrajectory>> PathTrajectory::Waypoints(
    const common::Geodetic& origin, const std::vector<Eigen::Vector2d>& w,
    const FlightProfile& profile) {
  if (w.size() < 2) return common::InvalidArgument("a waypoint path needs at least two waypoints");
  if (!(profile.speed_mps > 0) || !(profile.max_bank_rad > 0 && profile.max_bank_rad < 1.4)) {
    return common::InvalidArgument("speed must be positive and the bank limit within (0, 80) deg");
  }
  std::unique_ptr<PathTrajectory> p(new PathTrajectory(origin, profile));
  const double R = profile.TurnRadius();
  Eigen::Vector2d cursor = w[0];
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d a = w[i] - w[i - 1], b = w[i + 1] - w[i];
    if (a.norm() < 1e-6 || b.norm() < 1e-6) {
      return common::InvalidArgument("waypoints " + std::to_string(i) +
                                     " and its neighbour coincide");
    }
    const double ha = HeadingOf(a), hb = HeadingOf(b);
    const double turn = common::WrapPi(hb - ha);
    if (std::abs(turn) > std::numbers::pi - 1e-3) {
      return common::InvalidArgument("waypoint " + std::to_string(i) +
                                     " reverses the course; add a waypoint to turn around");
    }
    const double T = R * std::tan(std::abs(turn) / 2);
    const Eigen::Vector2d arc_start = w[i] - T * a.normalized();
    if ((arc_start - w[i - 1]).norm() > a.norm() || T > 0.5 * b.norm() + 1e-9 ||
        (arc_start - cursor).dot(a) < -1e-6) {
      return common::InvalidArgument("the turn at waypoint " + std::to_string(i) + " needs " +
                                     common::ExactText(std::round(T)) +
                                     " m of leg on each side at a turn radius of " +
                                     common::ExactText(std::round(R)) +
                                     " m; move the waypoints apart, fly slower or allow more bank");
    }
    p->AddLine(cursor, arc_start);
    p->AddArc(arc_start, ha, R, turn > 0 ? 1 : -1, std::abs(turn));
    cursor = w[i] + T * b.normalized();
  }
  p->AddLine(cursor, w.back());
  if (p->segments_.empty()) return common::InvalidArgument("the waypoint path has no length");
  p->description_ = std::to_string(w.size()) + " waypoints, " +
                    common::ExactText(std::round(p->total_length_)) + " m";
  return p;
}

common::StatusOr<std::unique_ptr<PathTrajectory>> PathTrajectory::Lawnmower(
    const common::Geodetic& center, double width, double length, double spacing, double heading,
    const FlightProfile& profile) {
  const double R = profile.TurnRadius();
  if (!(spacing > 0) || !(width >= 0) || !(length > 0)) {
    return common::InvalidArgument("lawnmower width, length and spacing must be positive");
  }
  if (spacing / 2 < R - 1e-6) {
    return common::InvalidArgument(
        "lane spacing " + common::ExactText(spacing) +
        " m is tighter than a U-turn at the bank limit allows (at least " +
        common::ExactText(std::ceil(2 * R)) +
        " m); widen the spacing, fly slower or allow more bank");
  }
  const int lanes = std::max(1, int(std::floor(width / spacing + 1e-9)) + 1);
  std::unique_ptr<PathTrajectory> p(new PathTrajectory(center, profile));
  const Eigen::Vector2d along = Dir(heading), across = Dir(heading + std::numbers::pi / 2);
  const double offset0 = -(lanes - 1) * spacing / 2;
  for (int i = 0; i < lanes; ++i) {
    const int dir = i % 2 == 0 ? 1 : -1;
    const Eigen::Vector2d mid = (offset0 + i * spacing) * across;
    const Eigen::Vector2d a = mid - dir * (length / 2) * along,
                          b = mid + dir * (length / 2) * along;
    p->AddLine(a, b);
    if (i + 1 < lanes) {
      // Lanes step to the right of the first heading: right turn out of even lanes.
      p->AddArc(b, HeadingOf(double(dir) * along), spacing / 2, dir, std::numbers::pi);
    }
  }
  p->description_ = "lawnmower " + std::to_string(lanes) + " lanes of " +
                    common::ExactText(length) + " m, " + common::ExactText(spacing) + " m apart";
  return p;
}

common::StatusOr<std::unique_ptr<PathTrajectory>> PathTrajectory::Racetrack(
    const common::Geodetic& center, double length, double heading, int laps,
    const FlightProfile& profile) {
  if (!(length >= 0) || laps < 1) {
    return common::InvalidArgument("racetrack length must be >= 0 and laps >= 1");
  }
  const double R = profile.TurnRadius();
  std::unique_ptr<PathTrajectory> p(new PathTrajectory(center, profile));
  const Eigen::Vector2d along = Dir(heading), across = Dir(heading + std::numbers::pi / 2);
  const Eigen::Vector2d a = -R * across - (length / 2) * along;
  const Eigen::Vector2d b = -R * across + (length / 2) * along;
  const Eigen::Vector2d c = R * across + (length / 2) * along;
  const Eigen::Vector2d d = R * across - (length / 2) * along;
  for (int i = 0; i < laps; ++i) {
    p->AddLine(a, b);
    p->AddArc(b, heading, R, +1, std::numbers::pi);
    p->AddLine(c, d);
    p->AddArc(d, heading + std::numbers::pi, R, +1, std::numbers::pi);
  }
  p->description_ = "racetrack " + std::to_string(laps) + " laps, legs of " +
                    common::ExactText(length) + " m, turn radius " +
                    common::ExactText(std::round(R)) + " m";
  return p;
}

// ---- CSV ----

common::StatusOr<std::unique_ptr<CsvTrajectory>> CsvTrajectory::Read(const std::string& path) {
  std::ifstream in(path);
  if (!in) return common::NotFound("trajectory CSV '" + path + "' cannot be read");
  std::string line;
  if (!std::getline(in, line))
    return common::InvalidArgument("trajectory CSV '" + path + "' is empty");
  std::map<std::string, int> col;
  {
    std::stringstream ss(line);
    std::string name;
    for (int i = 0; std::getline(ss, name, ','); ++i) {
      while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
      col[name] = i;
    }
  }
  const char* need[] = {"time_s",   "lat_deg",   "lon_deg", "height_m",
                        "roll_deg", "pitch_deg", "yaw_deg"};
  int idx[7];
  for (int k = 0; k < 7; ++k) {
    auto it = col.find(need[k]);
    if (it == col.end()) {
      return common::InvalidArgument("trajectory CSV '" + path + "' has no column '" + need[k] +
                                     "' (needs time_s, lat_deg, lon_deg, height_m, roll_deg, "
                                     "pitch_deg, yaw_deg)");
    }
    idx[k] = it->second;
  }
  std::unique_ptr<CsvTrajectory> t(new CsvTrajectory());
  t->path_ = path;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    double v[7];
    for (int k = 0; k < 7; ++k) {
      char* end = nullptr;
      const std::string& s = idx[k] < int(cells.size()) ? cells[idx[k]] : std::string();
      v[k] = std::strtod(s.c_str(), &end);
      if (s.empty() || !std::isfinite(v[k])) {
        return common::InvalidArgument("trajectory CSV '" + path + "' line " +
                                       std::to_string(lineno) + ": '" + need[k] +
                                       "' is not a number");
      }
    }
    if (!t->rows_.empty() && !(v[0] > t->rows_.back().t)) {
      return common::InvalidArgument("trajectory CSV '" + path + "' line " +
                                     std::to_string(lineno) + ": time_s must increase");
    }
    if (std::abs(v[1]) > 90) {
      return common::InvalidArgument("trajectory CSV '" + path + "' line " +
                                     std::to_string(lineno) + ": latitude out of range");
    }
    t->rows_.push_back({v[0], v[1], v[2], v[3], v[4], v[5], v[6]});
  }
  if (t->rows_.size() < 2) {
    return common::InvalidArgument("trajectory CSV '" + path + "' needs at least two rows");
  }
  return t;
}

double CsvTrajectory::Duration() const { return rows_.back().t - rows_.front().t; }

TrajectorySample CsvTrajectory::At(double t) const {
  const double abs_t = std::clamp(rows_.front().t + t, rows_.front().t, rows_.back().t);
  size_t i = std::upper_bound(rows_.begin(), rows_.end(), abs_t,
                              [](double v, const Row& r) { return v < r.t; }) -
             rows_.begin();
  i = std::clamp<size_t>(i, 1, rows_.size() - 1);
  const Row& a = rows_[i - 1];
  const Row& b = rows_[i];
  const double f = (abs_t - a.t) / (b.t - a.t);
  auto lerp = [f](double x, double y) { return x + f * (y - x); };
  auto lerp_angle = [f](double x, double y) {
    return x + f * common::RadToDeg(common::WrapPi(common::DegToRad(y - x)));
  };
  TrajectorySample s;
  s.t = t;
  s.position = {common::DegToRad(lerp(a.lat, b.lat)), common::DegToRad(lerp_angle(a.lon, b.lon)),
                lerp(a.h, b.h)};
  s.attitude = {common::DegToRad(lerp_angle(a.roll, b.roll)),
                common::DegToRad(lerp(a.pitch, b.pitch)),
                common::WrapPi(common::DegToRad(lerp_angle(a.yaw, b.yaw)))};
  const common::LocalNed ned(s.position);
  const double dt = b.t - a.t;
  s.velocity_ned = (ned.ToNed({common::DegToRad(b.lat), common::DegToRad(b.lon), b.h}) -
                    ned.ToNed({common::DegToRad(a.lat), common::DegToRad(a.lon), a.h})) /
                   dt;
  return s;
}

}  // namespace navmark::sim
