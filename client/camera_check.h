// Whether the camera looks miscalibrated, from a flight's fixes: on average over the flight the
// image's own attitude is off the INS's by more than the INS's error can explain (a mount
// rotation, a principal point), or the fixes' height above the ground is scaled against the
// INS's (a focal length: over flat ground seen from above, f and the height trade exactly).
// The dissertation's nominal calibration gave fixes "consistently biased" across the whole
// flight (§5.5.2); this names that in the run's summary, "run navmark calibrate" (§5.3.2),
// instead of flying on fixes the navigation solution refuses or, worse, takes.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace navmark::client {

// One fix's evidence.
struct CameraEvidence {
  // The image's own attitude minus the INS's (rad, roll, pitch, yaw) and both sigmas; only
  // with the attitude estimated.
  bool has_attitude = false;
  Eigen::Vector3d attitude_minus_ins = Eigen::Vector3d::Zero();
  Eigen::Vector3d image_attitude_sigma = Eigen::Vector3d::Zero();
  Eigen::Vector3d ins_attitude_sigma = Eigen::Vector3d::Zero();
  // Heights above the terrain under the frame (m): the fix's, the INS's, and the INS height's
  // sigma.
  double fix_agl_m = 0, ins_agl_m = 0, ins_height_sigma_m = 0;
};

struct CameraCheckOptions {
  // Fewer: nothing is said. The offsets are held against the INS's sigma, which does not
  // shrink with their number, and their median stands a few wrong fixes, so a handful says
  // as much as a flight.
  int min_fixes = 5;
  double sigmas = 3;  // how far beyond what the INS explains
  // Smaller offsets are not named, however certain: within what a calibration would change.
  double min_attitude_rad = 0.25 * 3.14159265358979323846 / 180;
  double min_height_ratio = 0.01;
};

class CameraCheck {
 public:
  explicit CameraCheck(CameraCheckOptions options = {}) : o_(options) {}
  // One fix's evidence; a height that is not a positive finite number leaves it out.
  void Add(const CameraEvidence& e);
  // Empty when the fixes look consistent with the camera file (or are too few to say);
  // otherwise one line for the run's summary, starting "camera looks miscalibrated: run navmark
  // calibrate", with what was seen.
  std::string Finding() const;
  int fixes() const { return int(ratio_.size()); }

 private:
  CameraCheckOptions o_;
  std::vector<Eigen::Vector3d> offset_;  // per fix with an attitude
  Eigen::Vector3d image_var_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d ins_var_sum_ = Eigen::Vector3d::Zero();
  std::vector<double> ratio_;  // fix over INS height above the ground, per fix
  double ratio_sigma_sum_ = 0;
};

}  // namespace navmark::client
