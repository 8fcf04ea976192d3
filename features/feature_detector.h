// Keypoint detection and description with OpenCV (§3.2, eq. 68) for each descriptor kind: the
// one place that creates detectors, with the settings ingest builds the database with and the
// aircraft describes its frames with (they must agree, or descriptors do not match), and that
// checks what OpenCV returns.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "common/descriptor_kind.h"
#include "common/status.h"

namespace navmark::features {

// OpenCV's own detection threshold of each kind, the one the aircraft describes frames with:
// BRISK's and ORB's FAST threshold (grey levels, 30 and 20), AKAZE's detector response
// (0.001) and SIFT's contrast threshold (0.04). Lower finds more, weaker keypoints.
double DefaultThreshold(common::DescriptorKind kind);

// Checks a threshold typed for `kind` (0 stands for the default): FAST thresholds are whole
// grey levels 1-255, AKAZE's and SIFT's lie in (0, 1).
common::Status ValidateThreshold(common::DescriptorKind kind, double threshold);

class FeatureDetector {
 public:
  // `max_features_hint` bounds detectors that need a count (ORB); others find all keypoints.
  // `threshold` is the kind's detection threshold (see DefaultThreshold; 0: the default).
  static common::StatusOr<FeatureDetector> Create(common::DescriptorKind kind,
                                                  int max_features_hint, double threshold = 0);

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

// A frame's keypoints and descriptors, detected once on board and shared by the wide-area
// search and fine tracking.
struct FrameFeatures {
  cv::Mat grey;  // the frame itself (shared, not copied): template matching reads it
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  double extract_ms = 0;
};

// By the detector the database was built with. SIFT is not matched on board (its
// descriptors are float) and templates are matched to the frame itself: both give no
// keypoints. `max_features` bounds ORB, as at ingest.
common::StatusOr<FrameFeatures> DetectFrameFeatures(const cv::Mat& grey,
                                                    common::DescriptorKind kind,
                                                    int max_features = 5000);

}  // namespace navmark::features
