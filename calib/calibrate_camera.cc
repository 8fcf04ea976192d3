#include "calib/calibrate_camera.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "common/camera_pose.h"

namespace navmark::calib {
namespace {

constexpr int kN = kNumCameraParameters;

// One inlier's reprojection error, with everything that does not depend on the calibration
// state computed once: the landmark relative to the body origin in body axes (d), and how the
// source's NED bias appears in body axes (M). Coordinates relative to the body keep the
// numbers metres, not ECEF's millions (§5.3.2, eq. 96 with the pose held at the reference).
struct ReprojectionCost {
  Eigen::Vector3d d;
  Eigen::Matrix3d M;
  Eigen::Matrix3d R_nom_T;  // nominal camera-to-body rotation, transposed
  Eigen::Vector3d lever_nom;
  Eigen::Vector2d pixel;
  double inv_sigma = 1;

  template <typename T>
  bool operator()(const T* cam, const T* bias, T* res) const {
    // x_body = R_body_ecef^T (X_stored - M' b - body) - lever
    T xb[3];
    for (int i = 0; i < 3; ++i) {
      xb[i] = T(d[i]) - (T(M(i, 0)) * bias[0] + T(M(i, 1)) * bias[1] + T(M(i, 2)) * bias[2]) -
              (T(lever_nom[i]) + cam[kLeverX + i]);
    }
    // True mount: R_cam_body = R_err R_nom, R_err a rotation about the body axes.
    const T minus_r[3] = {-cam[kMountRoll], -cam[kMountPitch], -cam[kMountYaw]};
    T xr[3];
    ceres::AngleAxisRotatePoint(minus_r, xb, xr);
    T xc[3];
    for (int i = 0; i < 3; ++i)
      xc[i] = T(R_nom_T(i, 0)) * xr[0] + T(R_nom_T(i, 1)) * xr[1] + T(R_nom_T(i, 2)) * xr[2];
    if (!(xc[2] > T(0))) return false;
    const T x = xc[0] / xc[2], y = xc[1] / xc[2];
    const T r2 = x * x + y * y;
    const T s = T(1) + cam[kK1] * r2 + cam[kK2] * r2 * r2;
    res[0] = (cam[kFx] * x * s + cam[kCx] - T(pixel.x())) * T(inv_sigma);
    res[1] = (cam[kFy] * y * s + cam[kCy] - T(pixel.y())) * T(inv_sigma);
    return true;
  }
};

// The weak prior that keeps parameters the data cannot see at their nominal values.
struct PriorCost {
  std::vector<double> nominal, inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* res) const {
    for (size_t i = 0; i < nominal.size(); ++i) res[i] = (x[i] - T(nominal[i])) * T(inv_sigma[i]);
    return true;
  }
};

struct State {
  std::array<double, kN> cam{};
  std::map<int, std::array<double, 3>> bias;  // per source id > 0
};

struct Setup {
  const std::vector<Observation>* obs;
  std::vector<ReprojectionCost> costs;
  std::array<double, kN> nominal{}, prior_sigma{};
  double bias_sigma = 50;
};

// What is held: camera parameters by index, bias components by (source, axis).
struct Held {
  std::array<bool, kN> cam{};
  std::set<std::pair<int, int>> bias;
};

struct Fit {
  ceres::Solver::Summary summary;
  std::array<double, kN> sigma{};
  std::map<int, Eigen::Matrix3d> bias_cov;
  // The joint covariance of every parameter: the camera's 12, then 3 per source in id order.
  Eigen::MatrixXd joint;
  bool covariance_ok = false;
};

// Builds and solves the problem from `state`; with `covariance`, the posterior too.
Fit Solve(const Setup& s, const Held& held, double pixel_sigma, double huber, State* state,
          bool covariance, double cov_scale = 1) {
  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  double no_bias[3] = {0, 0, 0};
  double* cam = state->cam.data();
  for (size_t i = 0; i < s.costs.size(); ++i) {
    ReprojectionCost c = s.costs[i];
    c.inv_sigma = 1 / pixel_sigma;
    const int src = (*s.obs)[i].source_id;
    double* b = src > 0 ? state->bias.at(src).data() : no_bias;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ReprojectionCost, 2, kN, 3>(new ReprojectionCost(c)),
        new ceres::HuberLoss(huber), cam, b);
  }
  if (problem.HasParameterBlock(no_bias)) problem.SetParameterBlockConstant(no_bias);
  // A held parameter gets a prior a million times tighter instead of a SubsetManifold: Debian's
  // Ceres 2.1 frees memory it did not allocate when a covariance block has a manifold
  // (AddressSanitizer, GetCovarianceBlockInTangentOrAmbientSpace). Its value is reset to
  // nominal after the solve; it moves by parts per million of its prior sigma meanwhile.
  constexpr double kHeld = 1e6;
  {
    auto* p = new PriorCost;
    for (int k = 0; k < kN; ++k) {
      p->nominal.push_back(s.nominal[k]);
      p->inv_sigma.push_back((held.cam[k] ? kHeld : 1.0) / s.prior_sigma[k]);
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, kN, kN>(p), nullptr, cam);
  }
  for (auto& [src, b] : state->bias) {
    auto* p = new PriorCost;
    p->nominal = {0, 0, 0};
    int n_held = 0;
    for (int a = 0; a < 3; ++a) {
      const bool h = held.bias.count({src, a}) > 0;
      n_held += h;
      p->inv_sigma.push_back((h ? kHeld : 1.0) / s.bias_sigma);
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(p), nullptr,
                             b.data());
    if (n_held == 3) problem.SetParameterBlockConstant(b.data());
  }

  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  o.max_num_iterations = 50;
  o.function_tolerance = 1e-8;
  o.parameter_tolerance = 1e-10;
  o.logging_type = ceres::SILENT;
  Fit fit;
  ceres::Solve(o, &problem, &fit.summary);
  for (int k = 0; k < kN; ++k)
    if (held.cam[k]) state->cam[k] = s.nominal[k];
  for (const auto& [src, a] : held.bias) state->bias.at(src)[a] = 0;
  if (!covariance) return fit;

  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  copt.null_space_rank = -1;  // keep going over a degenerate direction; its sigma is huge
  ceres::Covariance cov(copt);
  std::vector<const double*> free{cam};
  for (auto& [src, b] : state->bias)
    if (!problem.IsParameterBlockConstant(b.data())) free.push_back(b.data());
  std::vector<std::pair<const double*, const double*>> blocks;
  for (size_t i = 0; i < free.size(); ++i)
    for (size_t j = i; j < free.size(); ++j) blocks.push_back({free[i], free[j]});
  if (!cov.Compute(blocks, &problem)) return fit;
  {
    // Offsets of the blocks in the joint matrix (constant bias blocks keep rows of zeros).
    std::map<const double*, std::pair<int, int>> at{{cam, {0, kN}}};
    int o = kN;
    for (auto& [src, b] : state->bias) at[b.data()] = {o, 3}, o += 3;
    fit.joint = Eigen::MatrixXd::Zero(o, o);
    for (const auto& [a, b] : blocks) {
      const auto [ia, na] = at.at(a);
      const auto [ib, nb] = at.at(b);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(na, nb);
      cov.GetCovarianceBlock(a, b, m.data());
      fit.joint.block(ia, ib, na, nb) = m;
      fit.joint.block(ib, ia, nb, na) = m.transpose();
    }
  }
  fit.joint *= cov_scale;
  for (int k = 0; k < kN; ++k) fit.sigma[k] = std::sqrt(std::max(0.0, fit.joint(k, k)));
  int at = kN;
  for (auto& [src, b] : state->bias) fit.bias_cov[src] = fit.joint.block<3, 3>(at, at), at += 3;
  fit.covariance_ok = true;
  return fit;
}

// Residual (px) of every observation under `state`; NaN where the landmark is behind.
std::vector<Eigen::Vector2d> Residuals(const Setup& s, const State& state) {
  std::vector<Eigen::Vector2d> out;
  const double zero[3] = {0, 0, 0};
  for (size_t i = 0; i < s.costs.size(); ++i) {
    ReprojectionCost c = s.costs[i];
    c.inv_sigma = 1;
    const int src = (*s.obs)[i].source_id;
    const double* b = src > 0 ? state.bias.at(src).data() : zero;
    double r[2];
    if (c(state.cam.data(), b, r)) {
      out.emplace_back(r[0], r[1]);
    } else {
      out.emplace_back(std::nan(""), std::nan(""));
    }
  }
  return out;
}

// 1.4826 x the median absolute residual component: the pixel sigma, robust to outliers.
double RobustSigma(const std::vector<Eigen::Vector2d>& r) {
  std::vector<double> a;
  for (const auto& v : r)
    if (v.allFinite()) a.push_back(std::abs(v.x())), a.push_back(std::abs(v.y()));
  if (a.empty()) return 1;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return std::max(1.4826 * a[a.size() / 2], 0.05);
}

double Rms(const std::vector<Eigen::Vector2d>& r, double clip) {
  double s = 0;
  int n = 0;
  for (const auto& v : r) {
    if (!v.allFinite() || v.norm() > clip) continue;
    s += v.squaredNorm();
    ++n;
  }
  return n ? std::sqrt(s / n) : 0;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Why a flight might not observe a parameter, for the report.
const char* Hint(const std::string& name) {
  if (name.rfind("lever_arm", 0) == 0)
    return "a lever arm of a metre moves a fix by about as much as a source bias does; only "
           "heading changes tell them apart";
  if (name == "cx" || name == "cy")
    return "a principal point shift looks like a small mount rotation; the rotation takes it";
  if (name == "k1" || name == "k2") return "too few inliers near the image edges";
  if (name.rfind("bias_down", 0) == 0 || name == "fx" || name == "fy")
    return "over flat ground at one height the focal length and the vertical bias both scale "
           "the image: fly at two heights, or bank";
  return "the flight's geometry does not constrain it";
}

// Which of two parameters the flight cannot tell apart to hold: higher first. The mount
// rotation, focal length and horizontal bias decide where a fix lands; the principal point,
// the vertical bias and distortion less; the lever arm, below a metre, least.
int Rank(const std::string& name) {
  if (name.rfind("lever_arm", 0) == 0 || name == "k1" || name == "k2") return 2;
  if (name == "cx" || name == "cy" || name.rfind("bias_down", 0) == 0) return 1;
  return 0;
}

}  // namespace

const char* CameraParameterName(int p) {
  static const char* names[kN] = {"fx",        "fy",          "cx",          "cy",
                                  "k1",        "k2",          "mount_roll",  "mount_pitch",
                                  "mount_yaw", "lever_arm_x", "lever_arm_y", "lever_arm_z"};
  return p >= 0 && p < kN ? names[p] : "?";
}

std::optional<Eigen::Vector2d> ProjectWithCalibration(const common::PinholeIntrinsics& camera,
                                                      const common::CameraMount& mount,
                                                      const ReferenceFrame& frame,
                                                      const Eigen::Vector3d& landmark_ecef,
                                                      const Eigen::Vector3d& bias_ned) {
  const common::Geodetic g = common::EcefToGeodetic(landmark_ecef);
  const Eigen::Vector3d true_ecef = landmark_ecef - common::EcefToNedAt(g).transpose() * bias_ned;
  const common::CameraPose pose = common::CameraPoseFromBody(frame.body, frame.attitude, mount);
  return common::ProjectEcef(pose, camera, true_ecef);
}

namespace {

// Every observation names a frame and is finite; the flight is long enough.
common::Status CheckObservations(const std::vector<ReferenceFrame>& frames,
                                 const std::vector<Observation>& obs, const CalibrationOptions& o,
                                 std::set<int>* seen_frames) {
  for (const Observation& ob : obs) {
    if (ob.frame < 0 || ob.frame >= int(frames.size()))
      return common::InvalidArgument("an observation names frame " + std::to_string(ob.frame) +
                                     " of " + std::to_string(frames.size()));
    if (!ob.pixel.allFinite() || !ob.landmark_ecef.allFinite())
      return common::InvalidArgument("an observation is not finite");
    seen_frames->insert(ob.frame);
  }
  if (int(seen_frames->size()) < o.min_frames || int(obs.size()) < o.min_observations) {
    return common::FailedPrecondition(
        "the calibration flight is too short: " + std::to_string(seen_frames->size()) +
        " frames with " + std::to_string(obs.size()) +
        " inliers near the reference; a "
        "calibration needs at least " +
        std::to_string(o.min_frames) + " frames and " + std::to_string(o.min_observations) +
        " inliers: fly longer (with turns and a change of height), or check that the flight "
        "was preloaded");
  }
  return common::OkStatus();
}

// The problem: the priors at nominal, one reprojection cost per observation (its landmark in
// the frame's body axes, held at the reference pose), a zero bias per source in `state`.
Setup MakeSetup(const common::PinholeIntrinsics& nominal, const common::CameraMount& nominal_mount,
                const std::vector<ReferenceFrame>& frames, const std::vector<Observation>& obs,
                const CalibrationOptions& o, State* state) {
  Setup s;
  s.obs = &obs;
  s.bias_sigma = o.bias_sigma_m;
  s.nominal = {nominal.fx, nominal.fy, nominal.cx, nominal.cy, nominal.k1, nominal.k2,
               0,          0,          0,          0,          0,          0};
  const double f = 0.5 * (nominal.fx + nominal.fy);
  s.prior_sigma = {o.focal_sigma_fraction * f,
                   o.focal_sigma_fraction * f,
                   o.principal_point_sigma_px,
                   o.principal_point_sigma_px,
                   o.k1_sigma,
                   o.k2_sigma,
                   o.mount_sigma_rad,
                   o.mount_sigma_rad,
                   o.mount_sigma_rad,
                   o.lever_arm_sigma_m,
                   o.lever_arm_sigma_m,
                   o.lever_arm_sigma_m};
  // Per frame: body origin and rotation, once.
  std::vector<Eigen::Vector3d> body_ecef(frames.size());
  std::vector<Eigen::Matrix3d> R_body_ecef_T(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    body_ecef[i] = common::GeodeticToEcef(frames[i].body);
    R_body_ecef_T[i] =
        (common::EcefToNedAt(frames[i].body).transpose() * common::BodyToNed(frames[i].attitude))
            .transpose();
  }
  state->cam = s.nominal;
  for (const Observation& ob : obs) {
    ReprojectionCost c;
    const Eigen::Matrix3d& A = R_body_ecef_T[ob.frame];
    c.d = A * (ob.landmark_ecef - body_ecef[ob.frame]);
    c.M = A * common::EcefToNedAt(common::EcefToGeodetic(ob.landmark_ecef)).transpose();
    c.R_nom_T = nominal_mount.R_cam_body.transpose();
    c.lever_nom = nominal_mount.lever_arm_body;
    c.pixel = ob.pixel;
    s.costs.push_back(c);
    if (ob.source_id > 0) state->bias.try_emplace(ob.source_id, std::array<double, 3>{0, 0, 0});
  }
  return s;
}

// What the options say not to estimate, held and named.
void HoldAsked(const CalibrationOptions& o, const State& state, Held* held,
               CalibrationResult* out) {
  auto hold_group = [&](std::initializer_list<int> ps, const std::string& why) {
    for (int p : ps) {
      held->cam[p] = true;
      out->held_parameters.push_back({CameraParameterName(p), why});
    }
  };
  if (!o.distortion) hold_group({kK1, kK2}, "not estimated (asked)");
  if (!o.lever_arm) hold_group({kLeverX, kLeverY, kLeverZ}, "not estimated (asked)");
  if (!o.bias) {
    for (const auto& [src, b] : state.bias) {
      for (int a = 0; a < 3; ++a) held->bias.insert({src, a});
      out->held_parameters.push_back(
          {"bias[" + std::to_string(src) + "]", "not estimated (asked)"});
    }
  }
}

const char* const kAxis[3] = {"north", "east", "down"};

std::string BiasName(int src, int axis) {
  return std::string("bias_") + kAxis[axis] + "[" + std::to_string(src) + "]";
}

// The next parameter to hold at nominal, and why; none (name empty) when every free one is
// observed, and apart from the others.
struct ToHold {
  std::string name, why;
  int cam = -1;                     // a camera parameter, or
  std::pair<int, int> bias{0, -1};  // a source's bias axis
};

// The free parameter whose sigma from the flight is least below its prior's, beyond
// max_sigma_ratio of it.
ToHold LeastObserved(const Setup& s, const Held& held, const Fit& fit,
                     const CalibrationOptions& o) {
  ToHold h;
  double worst = o.max_sigma_ratio, post = 0, prior = 0;
  for (int k = 0; k < kN; ++k) {
    if (held.cam[k]) continue;
    const double r = fit.sigma[k] / s.prior_sigma[k];
    if (r > worst) {
      worst = r;
      h.cam = k;
      h.name = CameraParameterName(k);
      post = fit.sigma[k];
      prior = s.prior_sigma[k];
    }
  }
  for (const auto& [src, cv] : fit.bias_cov) {
    for (int a = 0; a < 3; ++a) {
      if (held.bias.count({src, a})) continue;
      const double r = std::sqrt(std::max(0.0, cv(a, a))) / s.bias_sigma;
      if (r > worst) {
        worst = r;
        h.cam = -1;
        h.bias = {src, a};
        h.name = BiasName(src, a);
        post = std::sqrt(cv(a, a));
        prior = s.bias_sigma;
      }
    }
  }
  if (!h.name.empty()) {
    h.why = "not observed by this flight (its sigma from the flight, " + Fmt(post) +
            ", is not below half the prior's " + Fmt(prior) +
            "): " + Hint(h.name.substr(0, h.name.find('['))) + "; held at nominal";
  }
  return h;
}

// Observed, but not apart from another parameter: of the pair correlated beyond
// max_correlation the most, the one that matters less for navigating, else the one the data
// sees least (largest posterior over prior sigma).
ToHold MostCorrelated(const Setup& s, const State& state, const Held& held, const Fit& fit,
                      const CalibrationOptions& o) {
  const Eigen::MatrixXd& J = fit.joint;
  std::vector<int> rows;
  std::vector<std::string> names;
  std::vector<double> ratio;
  for (int k = 0; k < kN; ++k) {
    if (held.cam[k]) continue;
    rows.push_back(k), names.push_back(CameraParameterName(k));
    ratio.push_back(fit.sigma[k] / s.prior_sigma[k]);
  }
  int at = kN;
  for (const auto& [src, b] : state.bias) {
    for (int a = 0; a < 3; ++a) {
      if (held.bias.count({src, a})) continue;
      rows.push_back(at + a);
      names.push_back(BiasName(src, a));
      ratio.push_back(std::sqrt(std::max(0.0, J(at + a, at + a))) / s.bias_sigma);
    }
    at += 3;
  }
  double rho_max = o.max_correlation;
  int pick = -1, other = -1;
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = i + 1; j < rows.size(); ++j) {
      // fx and fy share the image's scale: whatever that trades with (a vertical bias)
      // correlates them with each other too; the pair with the third party says more.
      if (rows[i] == kFx && rows[j] == kFy) continue;
      const double d = std::sqrt(J(rows[i], rows[i]) * J(rows[j], rows[j]));
      if (!(d > 0)) continue;
      const double rho = std::abs(J(rows[i], rows[j])) / d;
      if (rho > rho_max) {
        rho_max = rho;
        // Hold the one that matters less for navigating (the principal point before the
        // rotation that takes it, the lever arm before the bias); else the less observed.
        const int ri = Rank(names[i]), rj = Rank(names[j]);
        pick = ri != rj ? (ri > rj ? int(i) : int(j)) : ratio[i] >= ratio[j] ? int(i) : int(j);
        other = pick == int(i) ? int(j) : int(i);
      }
    }
  }
  ToHold h;
  if (pick < 0) return h;
  h.name = names[pick];
  h.why = "not observed apart from " + names[other] + " by this flight (correlation " +
          Fmt(rho_max) + "): " + Hint(h.name.substr(0, h.name.find('['))) + "; held at nominal";
  if (rows[pick] < kN) {
    h.cam = rows[pick];
    return h;
  }
  int off = kN;
  for (const auto& [src, b] : state.bias) {
    if (rows[pick] < off + 3) {
      h.bias = {src, rows[pick] - off};
      break;
    }
    off += 3;
  }
  return h;
}

// The residuals after, the robust pixel sigma, the outliers beyond 3 of it, and the RMS over
// the final fit's inliers before and after (the same observations).
void Summarise(const Setup& s, const State& state, size_t n_obs, CalibrationResult* out) {
  out->residual_after = Residuals(s, state);
  out->pixel_sigma = RobustSigma(out->residual_after);
  const double clip = 3 * out->pixel_sigma;
  for (const auto& r : out->residual_after)
    if (!r.allFinite() || r.norm() > clip) ++out->outliers;
  double sb = 0, sa = 0;
  int n = 0;
  for (size_t i = 0; i < n_obs; ++i) {
    const auto& a = out->residual_after[i];
    const auto& b = out->residual_before[i];
    if (!a.allFinite() || !b.allFinite() || a.norm() > clip) continue;
    sb += b.squaredNorm(), sa += a.squaredNorm(), ++n;
  }
  out->rms_before_px = n ? std::sqrt(sb / n) : Rms(out->residual_before, 1e9);
  out->rms_after_px = n ? std::sqrt(sa / n) : 0;
}

// The estimate as a camera, a mount and a bias per source, with the changes and sigmas.
common::Status Estimate(const common::PinholeIntrinsics& nominal,
                        const common::CameraMount& nominal_mount, const Setup& s,
                        const State& state, const Held& held, const Fit& fit,
                        CalibrationResult* out) {
  const auto& c = state.cam;
  out->camera = nominal;
  out->camera.fx = c[kFx], out->camera.fy = c[kFy], out->camera.cx = c[kCx],
  out->camera.cy = c[kCy];
  out->camera.k1 = c[kK1], out->camera.k2 = c[kK2];
  NAVMARK_RETURN_IF_ERROR(out->camera.Validate().WithContext("the estimated camera"));
  const Eigen::Vector3d rv(c[kMountRoll], c[kMountPitch], c[kMountYaw]);
  const Eigen::Matrix3d R_err =
      rv.norm() > 0 ? Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix()
                    : Eigen::Matrix3d::Identity();
  out->mount = nominal_mount;
  out->mount.R_cam_body = R_err * nominal_mount.R_cam_body;
  out->mount.lever_arm_body =
      nominal_mount.lever_arm_body + Eigen::Vector3d(c[kLeverX], c[kLeverY], c[kLeverZ]);
  for (int k = 0; k < kN; ++k) {
    out->delta[k] = c[k] - s.nominal[k];
    out->held[k] = held.cam[k];
    out->sigma[k] = held.cam[k] ? 0 : fit.sigma[k];
  }
  // Roll, pitch, yaw of the mount's rotation (the rotation vector's components are these to
  // first order; report the exact angles).
  const common::Attitude a = common::AttitudeFromBodyToNed(R_err);
  out->delta[kMountRoll] = a.roll, out->delta[kMountPitch] = a.pitch, out->delta[kMountYaw] = a.yaw;
  for (const auto& [src, b] : state.bias) {
    out->bias_ned[src] = Eigen::Vector3d(b[0], b[1], b[2]);
    const auto cov = fit.bias_cov.find(src);
    out->bias_cov[src] = cov != fit.bias_cov.end() ? cov->second : Eigen::Matrix3d::Zero();
  }
  return common::OkStatus();
}

}  // namespace

common::StatusOr<CalibrationResult> CalibrateCamera(const common::PinholeIntrinsics& nominal,
                                                    const common::CameraMount& nominal_mount,
                                                    const std::vector<ReferenceFrame>& frames,
                                                    const std::vector<Observation>& obs,
                                                    const CalibrationOptions& o) {
  NAVMARK_RETURN_IF_ERROR(nominal.Validate().WithContext("the nominal camera"));
  std::set<int> seen_frames;
  NAVMARK_RETURN_IF_ERROR(CheckObservations(frames, obs, o, &seen_frames));
  State state;
  const Setup s = MakeSetup(nominal, nominal_mount, frames, obs, o, &state);

  CalibrationResult out;
  out.frames = int(seen_frames.size());
  out.observations = int(obs.size());
  for (const Observation& ob : obs)
    if (ob.source_id > 0) ++out.observations_per_source[ob.source_id];
  out.residual_before = Residuals(s, state);
  Held held;
  HoldAsked(o, state, &held, &out);

  // A first fit at a nominal 1 px sets the robust pixel sigma; then fit at that sigma, and hold
  // the least observed parameter while any is not seen by the data.
  Solve(s, held, 1.0, o.huber_sigmas, &state, false);
  double sigma_px = RobustSigma(Residuals(s, state));
  // The errors of one frame's inliers share causes (its rendering, its matching, its reference
  // pose), so they do not average away as 1/sqrt(inliers): by default a frame's inliers count
  // as one frame's worth of evidence (the covariance scaled by inliers per frame).
  const double cov_scale = o.frame_correlated ? double(obs.size()) / seen_frames.size() : 1.0;
  Fit fit = Solve(s, held, sigma_px, o.huber_sigmas, &state, true, cov_scale);
  for (int round = 0; round < kN + 3 * int(state.bias.size()); ++round) {
    if (!fit.covariance_ok) return common::Internal("the calibration's covariance failed");
    ToHold h = LeastObserved(s, held, fit, o);
    if (h.name.empty()) h = MostCorrelated(s, state, held, fit, o);
    if (h.name.empty()) break;
    if (h.cam >= 0) {
      held.cam[h.cam] = true;
      state.cam[h.cam] = s.nominal[h.cam];
    } else {
      held.bias.insert(h.bias);
      state.bias[h.bias.first][h.bias.second] = 0;
    }
    out.held_parameters.push_back({h.name, h.why});
    fit = Solve(s, held, sigma_px, o.huber_sigmas, &state, true, cov_scale);
  }
  for (int p : {kFx, kFy, kMountRoll, kMountPitch, kMountYaw}) {
    if (!held.cam[p]) continue;
    std::string why;
    for (const auto& h : out.held_parameters)
      if (h.name == CameraParameterName(p)) why = h.reason;
    return common::FailedPrecondition(std::string("the calibration flight does not observe ") +
                                      CameraParameterName(p) + " (" + why +
                                      "): it is too straight and level; fly turns and a change "
                                      "of height");
  }
  out.solver_iterations = int(fit.summary.iterations.size());
  Summarise(s, state, obs.size(), &out);
  NAVMARK_RETURN_IF_ERROR(Estimate(nominal, nominal_mount, s, state, held, fit, &out));
  return out;
}

}  // namespace navmark::calib
