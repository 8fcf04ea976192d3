#include "client/camera_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace navmark::client {
namespace {

double Median(std::vector<double> v) {
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  if (v.size() % 2) return v[m];
  return (v[m] + *std::max_element(v.begin(), v.begin() + m)) / 2;
}

}  // namespace

void CameraCheck::Add(const CameraEvidence& e) {
  if (!(e.fix_agl_m > 0) || !(e.ins_agl_m > 0) || !std::isfinite(e.fix_agl_m) ||
      !std::isfinite(e.ins_agl_m)) {
    return;
  }
  ratio_.push_back(e.fix_agl_m / e.ins_agl_m);
  ratio_sigma_sum_ += std::isfinite(e.ins_height_sigma_m) ? e.ins_height_sigma_m / e.ins_agl_m : 0;
  if (e.has_attitude && e.attitude_minus_ins.allFinite() && e.image_attitude_sigma.allFinite() &&
      e.ins_attitude_sigma.allFinite()) {
    offset_.push_back(e.attitude_minus_ins);
    image_var_sum_ += e.image_attitude_sigma.cwiseAbs2();
    ins_var_sum_ += e.ins_attitude_sigma.cwiseAbs2();
  }
}

std::string CameraCheck::Finding() const {
  if (fixes() < o_.min_fixes) return "";
  std::string seen;
  auto add = [&](const char* what) {
    if (!seen.empty()) seen += "; ";
    seen += what;
  };
  char b[200];
  if (int(offset_.size()) >= o_.min_fixes) {
    // The INS's attitude error drifts slowly (minutes), so over a flight its mean is about as
    // large as the error itself: that, not the mean's shrinking sigma, is what the offset is
    // held against. The image's own noise does average out (the median's sigma is about
    // 1.25 times the mean's).
    const double n = double(offset_.size());
    const char* axis[] = {"roll", "pitch", "yaw"};
    for (int k = 0; k < 3; ++k) {
      std::vector<double> v;
      for (const auto& o : offset_) v.push_back(o[k]);
      const double median = Median(v);
      const double sigma = std::sqrt(ins_var_sum_[k] / n + 1.57 * image_var_sum_[k] / n / n);
      if (std::abs(median) > o_.sigmas * sigma && std::abs(median) > o_.min_attitude_rad) {
        std::snprintf(b, sizeof b, "the image's %s is %+.2f deg off the INS's (%.1f sigma)",
                      axis[k], median * 180 / 3.14159265358979323846, std::abs(median) / sigma);
        add(b);
      }
    }
  }
  // The INS's height error (a baro bias) does not average out either.
  const double ratio = Median(ratio_), sigma = ratio_sigma_sum_ / fixes();
  if (std::abs(ratio - 1) > o_.sigmas * sigma && std::abs(ratio - 1) > o_.min_height_ratio) {
    std::snprintf(b, sizeof b,
                  "the fixes' height above the ground is %+.1f %% of the INS's (%.1f sigma: the "
                  "focal length?)",
                  100 * (ratio - 1), std::abs(ratio - 1) / sigma);
    add(b);
  }
  if (seen.empty()) return "";
  std::snprintf(b, sizeof b, " (the median of %d fixes)", fixes());
  return "camera looks miscalibrated: run navmark calibrate. " + seen + b;
}

}  // namespace navmark::client
