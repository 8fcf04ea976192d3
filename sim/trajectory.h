// Where the aircraft is, and how it is oriented, at each moment of a simulated flight:
// patterns flown at constant speed and height with coordinated (banked) turns, or a recorded
// trajectory read from CSV.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "common/attitude.h"
#include "common/geodesy.h"
#include "common/status.h"

namespace navmark::sim {

struct TrajectorySample {
  double t = 0;                                            // s since the start
  common::Geodetic position;                               // of the body origin
  common::Attitude attitude;                               // body against local NED
  Eigen::Vector3d velocity_ned = Eigen::Vector3d::Zero();  // m/s
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double Duration() const = 0;  // s
  virtual TrajectorySample At(double t) const = 0;
  virtual std::string Describe() const = 0;
};

struct FlightProfile {
  double speed_mps = 60;
  double height_m = 1000;        // above the ellipsoid, held constant
  double max_bank_rad = 0.5236;  // 30 degrees: the turn radius is v^2 / (g tan(bank))
  double TurnRadius() const;
};

// A path of straight legs and circular arcs in the tangent plane of an origin, flown at the
// profile's speed and height. Turns are coordinated: roll = atan(v^2 / (g R)), yaw along the
// track (no wind), pitch 0. Roll steps in at the start of each turn.
class PathTrajectory : public Trajectory {
 public:
  // Fly-by waypoints (north, east metres from `origin`): each corner is rounded by an arc of
  // the profile's turn radius. Fails when two corners' arcs would overlap.
  static common::StatusOr<std::unique_ptr<PathTrajectory>> Waypoints(
      const common::Geodetic& origin, const std::vector<Eigen::Vector2d>& ne_m,
      const FlightProfile& profile);
  // Parallel lanes `spacing_m` apart covering `width_m` x `length_m` centred on `center`,
  // lanes along `heading_rad`, joined by half circles of radius spacing / 2 (which must be at
  // least the turn radius).
  static common::StatusOr<std::unique_ptr<PathTrajectory>> Lawnmower(
      const common::Geodetic& center, double width_m, double length_m, double spacing_m,
      double heading_rad, const FlightProfile& profile);
  // Two straight legs of `length_m` along `heading_rad` joined by half circles of the turn
  // radius (right turns), `laps` times round, centred on `center`.
  static common::StatusOr<std::unique_ptr<PathTrajectory>> Racetrack(const common::Geodetic& center,
                                                                     double length_m,
                                                                     double heading_rad, int laps,
                                                                     const FlightProfile& profile);

  double Duration() const override { return total_length_ / profile_.speed_mps; }
  TrajectorySample At(double t) const override;
  std::string Describe() const override { return description_; }
  double Length() const { return total_length_; }

 private:
  struct Segment {
    Eigen::Vector2d start;  // north, east
    double heading = 0;     // at the start, rad from north
    double length = 0;
    double radius = 0;  // 0: straight
    int turn = 0;       // +1 right (clockwise seen from above), -1 left
  };
  PathTrajectory(const common::Geodetic& origin, const FlightProfile& profile);
  void AddLine(const Eigen::Vector2d& from, const Eigen::Vector2d& to);
  void AddArc(const Eigen::Vector2d& from, double heading, double radius, int turn, double sweep);
  Eigen::Vector2d PointAt(double s, double* heading, double* roll) const;

  common::LocalNed plane_;
  FlightProfile profile_;
  std::vector<Segment> segments_;
  std::vector<double> starts_;  // cumulative path length at each segment's start
  double total_length_ = 0;
  std::string description_;
};

// A recorded trajectory: CSV with a header naming at least time_s, lat_deg, lon_deg,
// height_m, roll_deg, pitch_deg, yaw_deg (the flight folder's poses.csv qualifies). Positions
// and angles are interpolated linearly between rows.
class CsvTrajectory : public Trajectory {
 public:
  static common::StatusOr<std::unique_ptr<CsvTrajectory>> Read(const std::string& path);
  double Duration() const override;
  TrajectorySample At(double t) const override;
  std::string Describe() const override { return "CSV '" + path_ + "'"; }

 private:
  struct Row {
    double t, lat, lon, h, roll, pitch, yaw;  // degrees as in the file
  };
  std::string path_;
  std::vector<Row> rows_;
};

}  // namespace navmark::sim
