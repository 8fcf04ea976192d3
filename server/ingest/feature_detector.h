// Keypoint detection and description with OpenCV (§3.2, eq. 68) for each descriptor kind.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "common/descriptor_kind.h"
#include "common/status.h"

namespace navmark::server::ingest {

class FeatureDetector {
 public:
  // `max_features_hint` bounds detectors that need a count (ORB); others find all keypoints.
  static common::StatusOr<FeatureDetector> Create(common::DescriptorKind kind,
                                                  int max_features_hint);

  // Keypoints (in image coordinates, pixel centres at integers) and one descriptor row per
  // keypoint, `Info(kind).bytes` bytes each.
  common::Status DetectAndDescribe(const cv::Mat& grey, const cv::Mat& mask,
                                   std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);
  common::DescriptorKind kind() const { return kind_; }

 private:
  FeatureDetector() = default;
  common::DescriptorKind kind_{};
  cv::Ptr<cv::Feature2D> impl_;
};

}  // namespace navmark::server::ingest
