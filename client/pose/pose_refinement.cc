#include "client/pose/pose_refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>

namespace navmark::client::pose {
namespace {

// Whitened reprojection residual of one correspondence (eq. 87 with the Mahalanobis norm of
// eq. 88). Parameters: the rotation R_world_cam as an Eigen quaternion (x, y, z, w) and the
// camera centre.
struct ReprojectionCost {
  ReprojectionCost(const common::PinholeIntrinsics& k, const Correspondence& c,
                   const Eigen::Matrix2d& sqrt_info)
      : k_(k), pixel_(c.pixel), world_(c.world), sqrt_info_(sqrt_info) {}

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
    const Eigen::Matrix<T, 2, 1> w = sqrt_info_.cast<T>() * e;
    residual[0] = w[0];
    residual[1] = w[1];
    return true;
  }

  const common::PinholeIntrinsics k_;
  const Eigen::Vector2d pixel_;
  const Eigen::Vector3d world_;
  const Eigen::Matrix2d sqrt_info_;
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

}  // namespace

common::StatusOr<RefineResult> RefinePose(const common::PinholeIntrinsics& camera,
                                          const std::vector<Correspondence>& inliers,
                                          const Pose& start, const RefineOptions& o) {
  const size_t need = o.fix_rotation ? 2 : 3;
  if (inliers.size() < need) {
    return common::InvalidArgument("refinement needs at least " + std::to_string(need) +
                                   " correspondences, got " + std::to_string(inliers.size()));
  }
  Eigen::Quaterniond q(start.R_world_cam);
  q.normalize();
  double qv[4] = {q.x(), q.y(), q.z(), q.w()};
  double c[3] = {start.center.x(), start.center.y(), start.center.z()};
  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (const auto& corr : inliers) {
    const Eigen::Matrix2d S = ImageCovariance(camera, start, corr, o.landmark_uncertainty);
    const Eigen::Matrix2d sqrt_info = S.llt().matrixL().solve(Eigen::Matrix2d::Identity());
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3>(
        new ReprojectionCost(camera, corr, sqrt_info));
    problem.AddResidualBlock(cost, nullptr, qv, c);
  }
  if (!o.fix_rotation && o.rotation_prior_sigma_rad > 0) {
    const Eigen::Quaterniond q_prior =
        o.rotation_prior ? Eigen::Quaterniond(*o.rotation_prior).normalized() : q;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(
                                 new RotationPriorCost(q_prior, o.rotation_prior_sigma_rad)),
                             nullptr, qv);
  }
  problem.SetManifold(qv, new ceres::EigenQuaternionManifold());
  if (o.fix_rotation) problem.SetParameterBlockConstant(qv);
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_QR;
  sopt.max_num_iterations = o.max_iterations;
  sopt.num_threads = 1;
  sopt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return common::Internal("pose refinement failed: " + summary.message);
  }
  RefineResult r;
  r.iterations = int(summary.iterations.size());
  r.pose.R_world_cam =
      Eigen::Quaterniond(qv[3], qv[0], qv[1], qv[2]).normalized().toRotationMatrix();
  r.pose.center = Eigen::Vector3d(c[0], c[1], c[2]);
  r.rms_whitened = std::sqrt(2 * summary.final_cost / (2.0 * inliers.size()));  // prior's share too
  double sq = 0;
  for (const auto& corr : inliers) {
    const double e = ReprojectionError(camera, r.pose, corr);
    sq += e * e;
  }
  r.rms_px = std::sqrt(sq / inliers.size());
  if (!o.covariance) return r;

  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(copt);
  std::vector<std::pair<const double*, const double*>> blocks = {{c, c}};
  if (!o.fix_rotation) {
    blocks.push_back({qv, qv});
    blocks.push_back({c, qv});
  }
  if (!cov.Compute(blocks, &problem)) {
    return common::FailedPrecondition(
        "the pose is not determined by these correspondences "
        "(degenerate geometry): no covariance");
  }
  double cc[9];
  cov.GetCovarianceBlock(c, c, cc);
  r.center_cov = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(cc);
  if (!o.fix_rotation) {
    double rc[9];
    cov.GetCovarianceBlockInTangentSpace(qv, qv, rc);
    // Ceres' quaternion tangent is half the rotation vector (x + d = [cos|d|, sin|d| d/|d|] x,
    // a rotation by 2|d|): twice it is the rotation angle the covariance is stated in.
    r.rotation_cov = 4 * Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
    cov.GetCovarianceBlockInTangentSpace(c, qv, rc);
    r.center_rotation_cov = 2 * Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rc);
  }
  if (!r.center_cov.allFinite()) return common::Internal("pose covariance is not finite");
  return r;
}

}  // namespace navmark::client::pose
