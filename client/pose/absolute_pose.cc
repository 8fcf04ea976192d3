#include "client/pose/absolute_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace navmark::client::pose {
namespace {

Pose FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec, const Eigen::Vector3d& origin) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  Pose p;
  p.R_world_cam = Re;
  p.center = origin - Re.transpose() * te;  // x_cam = R (x - o) + t  =>  C = o - R^T t
  return p;
}

}  // namespace

AbsolutePoseEstimator::AbsolutePoseEstimator(const common::PinholeIntrinsics& camera,
                                             const std::vector<Correspondence>& data)
    : camera_(camera), data_(data), origin_(Eigen::Vector3d::Zero()) {
  for (const auto& c : data) origin_ += c.world;
  if (!data.empty()) origin_ /= double(data.size());
}

void AbsolutePoseEstimator::Minimal(const std::vector<int>& s, std::vector<Pose>* models) const {
  // Normalised image coordinates with K = I: the rays already carry the camera model.
  cv::Mat obj(3, 3, CV_64F), img(3, 2, CV_64F);
  for (int k = 0; k < 3; ++k) {
    const Correspondence& c = data_[s[k]];
    if (!(c.ray.z() > 1e-9)) return;
    const Eigen::Vector3d w = c.world - origin_;
    for (int j = 0; j < 3; ++j) obj.at<double>(k, j) = w[j];
    img.at<double>(k, 0) = c.ray.x() / c.ray.z();
    img.at<double>(k, 1) = c.ray.y() / c.ray.z();
  }
  std::vector<cv::Mat> rvecs, tvecs;
  const int n = cv::solveP3P(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvecs, tvecs,
                             cv::SOLVEPNP_AP3P);
  for (int i = 0; i < n; ++i) models->push_back(FromRvecTvec(rvecs[i], tvecs[i], origin_));
}

bool AbsolutePoseEstimator::NonMinimal(const std::vector<int>& pts, const Pose& start,
                                       Pose* out) const {
  if (pts.size() < 4) return false;
  cv::Mat obj(int(pts.size()), 3, CV_64F), img(int(pts.size()), 2, CV_64F);
  for (size_t k = 0; k < pts.size(); ++k) {
    const Correspondence& c = data_[pts[k]];
    const Eigen::Vector3d w = c.world - origin_;
    for (int j = 0; j < 3; ++j) obj.at<double>(int(k), j) = w[j];
    img.at<double>(int(k), 0) = c.ray.x() / c.ray.z();
    img.at<double>(int(k), 1) = c.ray.y() / c.ray.z();
  }
  cv::Mat R, rvec, tvec;
  cv::eigen2cv(Eigen::Matrix3d(start.R_world_cam), R);
  cv::Rodrigues(R, rvec);
  const Eigen::Vector3d t = -start.R_world_cam * (start.center - origin_);
  cv::eigen2cv(t, tvec);
  cv::solvePnPRefineLM(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec);
  *out = FromRvecTvec(rvec, tvec, origin_);
  return out->center.allFinite();
}

double AbsolutePoseEstimator::Residual(const Pose& m, int i) const {
  return ReprojectionError(camera_, m, data_[i]);
}

RansacResult<Pose> EstimateAbsolutePose(const common::PinholeIntrinsics& camera,
                                        const std::vector<Correspondence>& data,
                                        const RansacOptions& options) {
  AbsolutePoseEstimator est(camera, data);
  return LoRansac(est, options);
}

}  // namespace navmark::client::pose
