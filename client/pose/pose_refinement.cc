#include "client/pose/pose_refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>

namespace navmark::client::pose {
namespace {

// Whitened reprojection residual of one correspondence (eq. 87 with the Mahalanobis norm of
// eq. 88), divided by the noise's scale where one is given (read at each evaluation, so that
// one problem is solved again at another scale). Parameters: the rotation R_world_cam as an
// Eigen quaternion (x, y, z, w) and the camera centre.
struct ReprojectionCost {
  ReprojectionCost(const common::PinholeIntrinsics& k, const Correspondence& c,
                   const Eigen::Matrix2d& sqrt_info, const double* inv_scale = nullptr)
      : k_(k), pixel_(c.pixel), world_(c.world), sqrt_info_(sqrt_info), inv_scale_(inv_scale) {}

  template <typename T>
  bool operator()(const T* q, const T* centre, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> R(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> C(centre);
    const Eigen::Matrix<T, 3, 1> x = R * (world_.cast<T>() - C);
    if (!(x.z() > T(1e-9))) return false;
    T u = x.x() / x.z(), v = x.y() / x.z();
    if (k_.k1 != 0 || k_.k2 != 0) {
      const T r2 = u * u + v * v;
      const T s = T(1) + T(k_.k1) * r2 + T(k_.k2) * r2 * r2;
      u *= s;
      v *= s;
    }
    const Eigen::Matrix<T, 2, 1> e(T(k_.fx) * u + T(k_.cx) - T(pixel_.x()),
                                   T(k_.fy) * v + T(k_.cy) - T(pixel_.y()));
    const T f = inv_scale_ ? T(*inv_scale_) : T(1);
    const Eigen::Matrix<T, 2, 1> w = sqrt_info_.cast<T>() * e * f;
    residual[0] = w[0];
    residual[1] = w[1];
    return true;
  }

  const common::PinholeIntrinsics k_;
  const Eigen::Vector2d pixel_;
  const Eigen::Vector3d world_;
  const Eigen::Matrix2d sqrt_info_;
  const double* inv_scale_;
};

// The rotation's prior: the small-angle vector of q q_prior^-1 (twice the vector part of the
// difference quaternion), whitened by its standard deviation.
struct RotationPriorCost {
  RotationPriorCost(const Eigen::Quaterniond& prior, double sigma)
      : prior_inv_(prior.conjugate()), inv_sigma_(1 / sigma) {}
  template <typename T>
  bool operator()(const T* q, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> R(q);
    Eigen::Quaternion<T> d = R * prior_inv_.cast<T>();
    if (d.w() < T(0)) d.coeffs() = -d.coeffs();
    for (int i = 0; i < 3; ++i) residual[i] = T(2 * inv_sigma_) * d.vec()[i];
    return true;
  }
  const Eigen::Quaterniond prior_inv_;
  const double inv_sigma_;
};

// sigma_px^2 I + J_X Sigma_w J_X^T at the starting pose (pinhole Jacobian; distortion's share
// of it is second order for the landmark term).
Eigen::Matrix2d ImageCovariance(const common::PinholeIntrinsics& k, const Pose& p,
                                const Correspondence& c, bool landmarks) {
  Eigen::Matrix2d S = c.pixel_sigma * c.pixel_sigma * Eigen::Matrix2d::Identity();
  if (!landmarks) return S;
  const Eigen::Vector3d x = p.R_world_cam * (c.world - p.center);
  if (!(x.z() > 0)) return S;
  Eigen::Matrix<double, 2, 3> J;
  J << k.fx / x.z(), 0, -k.fx * x.x() / (x.z() * x.z()),  //
      0, k.fy / x.z(), -k.fy * x.y() / (x.z() * x.z());
  const Eigen::Matrix<double, 2, 3> JR = J * p.R_world_cam;
  return S + JR * c.world_cov * JR.transpose();
}

// The correspondences' whitened residuals (the noise model unscaled): their sum of squares,
// and with a Cauchy loss of scale c the same weighted as the loss weighs them
// (w = 1 / (1 + |r|^2 / c^2), iteratively reweighted least squares) with the weights' sum.
struct ImageResiduals {
  double chi2 = 0, weighted_chi2 = 0, weights = 0;
};

// One refinement problem: the correspondences' residuals, each whitened by its covariance
// (times the noise's scale, Rescale), and the rotation's prior (never scaled: its sigma is the
// INS's). Built once: solving again at another scale costs no new residual blocks.
class PoseProblem {
 public:
  PoseProblem(const common::PinholeIntrinsics& camera, const std::vector<Correspondence>& inliers,
              const Pose& start, const RefineOptions& o)
      : problem_(Options()), fix_rotation_(o.fix_rotation), cauchy_scale_(o.cauchy_scale) {
    Eigen::Quaterniond q(start.R_world_cam);
    q.normalize();
    qv_[0] = q.x(), qv_[1] = q.y(), qv_[2] = q.z(), qv_[3] = q.w();
    c_[0] = start.center.x(), c_[1] = start.center.y(), c_[2] = start.center.z();
    if (cauchy_scale_ > 0) {
      loss_ = std::make_unique<ceres::LossFunctionWrapper>(new ceres::CauchyLoss(cauchy_scale_),
                                                           ceres::TAKE_OWNERSHIP);
    }
    for (const auto& corr : inliers) {
      const Eigen::Matrix2d S = ImageCovariance(camera, start, corr, o.landmark_uncertainty);
      const Eigen::Matrix2d sqrt_info = S.llt().matrixL().solve(Eigen::Matrix2d::Identity());
      auto* cost = new ReprojectionCost(camera, corr, sqrt_info, &inv_scale_);
      costs_.push_back(cost);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3>(cost),
                                loss_.get(), qv_, c_);
    }
    if (!o.fix_rotation && o.rotation_prior_sigma_rad > 0) {
      const Eigen::Quaterniond q_prior =
          o.rotation_prior ? Eigen::Quaterniond(*o.rotation_prior).normalized() : q;
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(
                                    new RotationPriorCost(q_prior, o.rotation_prior_sigma_rad)),
                                nullptr, qv_);
    }
    problem_.SetManifold(qv_, new ceres::EigenQuaternionManifold());
    if (o.fix_rotation) problem_.SetParameterBlockConstant(qv_);
  }

  // The image's noise times `scale` (a sigma factor): the loss stays in stated sigmas (one
  // that moved with the scale made the fix respond to the INS attitude non-linearly:
  // fine_tracker_test's Jacobian).
  void Rescale(double scale) {
    inv_scale_ = 1 / scale;
    if (loss_) loss_->Reset(new ceres::CauchyLoss(cauchy_scale_ / scale), ceres::TAKE_OWNERSHIP);
  }

  // Solves in place; sets the pose and the iterations.
  common::Status Solve(int max_iterations, RefineResult* r) {
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::DENSE_QR;
    sopt.max_num_iterations = max_iterations;
    sopt.num_threads = 1;
    sopt.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(sopt, &problem_, &summary);
    if (!summary.IsSolutionUsable()) {
      return common::Internal("pose refinement failed: " + summary.message);
    }
    r->iterations += int(summary.iterations.size());
    r->pose.R_world_cam =
        Eigen::Quaterniond(qv_[3], qv_[0], qv_[1], qv_[2]).normalized().toRotationMatrix();
    r->pose.center = Eigen::Vector3d(c_[0], c_[1], c_[2]);
    return common::OkStatus();
  }

  // The image's residuals at the current solution, before any Rescale.
  ImageResiduals Residuals() const {
    ImageResiduals out;
    for (const ReprojectionCost* cost : costs_) {
      double w[2];
      if (!(*cost)(qv_, c_, w)) continue;
      const double r2 = w[0] * w[0] + w[1] * w[1];
      const double weight =
          cauchy_scale_ > 0 ? 1 / (1 + r2 / (cauchy_scale_ * cauchy_scale_)) : 1.0;
      out.chi2 += r2;
      out.weighted_chi2 += weight * r2;
      out.weights += weight;
    }
    return out;
  }

  // The covariance of the solution (Ceres' inverse of J^T J at it).
  common::Status Covariance(RefineResult* r) {
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance cov(copt);
    std::vector<std::pair<const double*, const double*>> blocks = {{c_, c_}};
    if (!fix_rotation_) {
      blocks.push_back({qv_, qv_});
      blocks.push_back({c_, qv_});
    }
    if (!cov.Compute(blocks, &problem_)) {
      return common::FailedPrecondition(
          "the pose is not determined by these correspondences "
          "(degenerate geometry): no covariance");
    }
    double cc[9];
    cov.GetCovarianceBlock(c_, c_, cc);
    r->center_cov = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(cc);
    if (!fix_rotation_) {
      double rc[9];
      cov.GetCovarianceBlockInTangentSpace(qv_, qv_, rc);
      // Ceres' quaternion tangent is half the rotation vector (x + d = [cos|d|, sin|d| d/|d|] x,
      // a rotation by 2|d|): twice it is the rotation angle the covariance is stated in.
      r->rotation_cov = 4 * Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
      cov.GetCovarianceBlockInTangentSpace(c_, qv_, rc);
      r->center_rotation_cov = 2 * Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
    }
    if (!r->center_cov.allFinite()) return common::Internal("pose covariance is not finite");
    return common::OkStatus();
  }

 private:
  static ceres::Problem::Options Options() {
    ceres::Problem::Options popt;
    popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
    popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // loss_, shared by all
    return popt;
  }
  // Declared before problem_, which refers to it, so that it outlives it.
  std::unique_ptr<ceres::LossFunctionWrapper> loss_;
  ceres::Problem problem_;
  std::vector<const ReprojectionCost*> costs_;  // owned by problem_'s cost functions
  double qv_[4], c_[3];
  double inv_scale_ = 1;
  bool fix_rotation_;
  double cauchy_scale_;
};

double RmsPx(const common::PinholeIntrinsics& camera, const Pose& pose,
             const std::vector<Correspondence>& inliers) {
  double sq = 0;
  for (const auto& corr : inliers) {
    const double e = ReprojectionError(camera, pose, corr);
    sq += e * e;
  }
  return std::sqrt(sq / double(inliers.size()));
}

}  // namespace

common::StatusOr<RefineResult> RefinePose(const common::PinholeIntrinsics& camera,
                                          const std::vector<Correspondence>& inliers,
                                          const Pose& start, const RefineOptions& o) {
  const size_t need = o.fix_rotation ? 2 : 3;
  if (inliers.size() < need) {
    return common::InvalidArgument("refinement needs at least " + std::to_string(need) +
                                   " correspondences, got " + std::to_string(inliers.size()));
  }
  RefineResult r;
  PoseProblem problem(camera, inliers, start, o);
  NAVMARK_RETURN_IF_ERROR(problem.Solve(o.max_iterations, &r));
  // The a posteriori variance factor of the image's residuals (their chi-square over its
  // degrees of freedom, 2n - 6 or 2n - 3): about 1 when the stated pixel and landmark noise
  // fit, larger where the matches are worse than stated (another year's imagery).
  // With a robust loss, the weighted residuals over the weighted degrees of freedom: the
  // matches it down-weighs count as they weigh.
  const int params = o.fix_rotation ? 3 : 6;
  const int dof = 2 * int(inliers.size()) - params;
  const ImageResiduals res = problem.Residuals();
  const double weighted_dof = 2 * res.weights - params;
  r.noise_scale = weighted_dof > 0 ? std::sqrt(res.weighted_chi2 / weighted_dof) : 1.0;
  r.rms_px = RmsPx(camera, r.pose, inliers);
  r.rms_whitened = std::sqrt(res.chi2 / (2.0 * inliers.size()));
  if (!o.covariance) return r;
  if (o.scale_noise_by_residuals && dof >= kMinScaleDof && weighted_dof >= kMinScaleDof) {
    // The image's noise re-stated at what its residuals show, and the pose solved again
    // against the unscaled prior: worse matches weigh less against the INS attitude, better
    // ones more, and the covariance says so (variance component estimation, Foerstner 1979;
    // one image group and one prior group, one step from the first solution). Never below
    // the floor: the residuals show only what the matches do not share (docs/aircraft.md:
    // floors 0.1, 0.2, 0.3, 0.5, 0.7 and none measured, for keypoints and for templates).
    r.noise_scale_applied = std::clamp(r.noise_scale, o.min_noise_scale, kMaxNoiseScale);
    const double s2 = r.noise_scale_applied * r.noise_scale_applied;
    if (!(o.rotation_prior_sigma_rad > 0) || o.fix_rotation) {
      // Without a prior the scaled cost is the first one over s^2 (the loss stays in stated
      // sigmas): the same pose, and the covariance times s^2; no second solve.
      NAVMARK_RETURN_IF_ERROR(problem.Covariance(&r));
      r.center_cov *= s2;
      r.rotation_cov *= s2;
      r.center_rotation_cov *= s2;
      return r;
    }
    problem.Rescale(r.noise_scale_applied);
    RefineResult again = r;
    NAVMARK_RETURN_IF_ERROR(problem.Solve(o.max_iterations, &again));
    NAVMARK_RETURN_IF_ERROR(problem.Covariance(&again));
    again.rms_px = RmsPx(camera, again.pose, inliers);
    return again;
  }
  NAVMARK_RETURN_IF_ERROR(problem.Covariance(&r));
  return r;
}

}  // namespace navmark::client::pose
