#include "features/feature_detector.h"

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "common/stopwatch.h"

namespace navmark::features {
using common::DescriptorKind;

double DefaultThreshold(DescriptorKind kind) {
  switch (kind) {
    case DescriptorKind::kBrisk:
      return 30;
    case DescriptorKind::kOrb:
      return 20;
    case DescriptorKind::kAkaze:
      return 0.001;
    case DescriptorKind::kSift:
      return 0.04;
    case DescriptorKind::kTemplate:
      return 0;
  }
  return 0;
}

common::Status ValidateThreshold(DescriptorKind kind, double t) {
  if (t == 0) return common::OkStatus();
  const std::string name(common::Name(kind));
  if (kind == DescriptorKind::kTemplate) {
    return common::InvalidArgument(
        "template landmarks have no detector threshold; their density is --template-spacing");
  }
  if (kind == DescriptorKind::kBrisk || kind == DescriptorKind::kOrb) {
    if (!(t >= 1 && t <= 255) || t != std::floor(t)) {
      return common::InvalidArgument(name + "'s detector threshold is a FAST threshold, a whole " +
                                     "number of grey levels 1-255 (default " +
                                     std::to_string(static_cast<int>(DefaultThreshold(kind))) +
                                     "; lower finds more keypoints)");
    }
    return common::OkStatus();
  }
  if (!(t > 0 && t < 1)) {
    return common::InvalidArgument(
        name + "'s detector threshold lies between 0 and 1 (default " +
        (kind == DescriptorKind::kAkaze ? std::string("0.001") : std::string("0.04")) +
        "; lower finds more keypoints)");
  }
  return common::OkStatus();
}

common::StatusOr<FeatureDetector> FeatureDetector::Create(DescriptorKind kind,
                                                          int max_features_hint, double threshold) {
  NAVMARK_RETURN_IF_ERROR(ValidateThreshold(kind, threshold));
  const double t = threshold == 0 ? DefaultThreshold(kind) : threshold;
  FeatureDetector d;
  d.kind_ = kind;
  switch (kind) {
    case DescriptorKind::kBrisk:
      d.impl_ = cv::BRISK::create(static_cast<int>(t));
      break;
    case DescriptorKind::kOrb:
      // OpenCV's defaults but the FAST threshold (the last argument).
      d.impl_ = cv::ORB::create(std::max(500, max_features_hint), 1.2f, 8, 31, 0, 2,
                                cv::ORB::HARRIS_SCORE, 31, static_cast<int>(t));
      break;
    case DescriptorKind::kAkaze:
      d.impl_ = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(t));
      break;
    case DescriptorKind::kSift:
      d.impl_ = cv::SIFT::create(0, 3, t);
      break;
    case DescriptorKind::kTemplate:
      return common::InvalidArgument(
          "template landmarks are not keypoints: they are cut by ExtractTemplates "
          "(features/template_patch.h)");
  }
  if (!d.impl_) return common::Internal("OpenCV could not create the detector");
  return d;
}

common::Status FeatureDetector::DetectAndDescribe(const cv::Mat& grey, const cv::Mat& mask,
                                                  std::vector<cv::KeyPoint>* keypoints,
                                                  cv::Mat* descriptors) {
  try {
    impl_->detectAndCompute(grey, mask, *keypoints, *descriptors);
  } catch (const cv::Exception& e) {
    return common::Internal(std::string("OpenCV failed to detect features: ") + e.what());
  }
  if (keypoints->empty()) return common::OkStatus();
  const int bytes = static_cast<int>(descriptors->cols * descriptors->elemSize());
  if (descriptors->rows != static_cast<int>(keypoints->size()) ||
      bytes != common::Info(kind_).bytes || !descriptors->isContinuous()) {
    return common::Internal("OpenCV returned descriptors of " + std::to_string(bytes) + " bytes; " +
                            std::string(common::Name(kind_)) + " should have " +
                            std::to_string(common::Info(kind_).bytes));
  }
  return common::OkStatus();
}

common::StatusOr<FrameFeatures> DetectFrameFeatures(const cv::Mat& grey, DescriptorKind kind,
                                                    int max_features) {
  FrameFeatures f;
  f.grey = grey;
  if (kind == DescriptorKind::kSift || kind == DescriptorKind::kTemplate) return f;
  const common::Stopwatch clock;
  // One detector per kind and count per thread: creating one costs more than a frame.
  static thread_local std::map<std::pair<DescriptorKind, int>, FeatureDetector> detectors;
  const int hint = kind == DescriptorKind::kOrb ? max_features : 0;
  auto it = detectors.find({kind, hint});
  if (it == detectors.end()) {
    NAVMARK_ASSIGN_OR_RETURN(FeatureDetector d, FeatureDetector::Create(kind, hint));
    it = detectors.emplace(std::make_pair(kind, hint), std::move(d)).first;
  }
  NAVMARK_RETURN_IF_ERROR(
      it->second.DetectAndDescribe(grey, cv::Mat(), &f.keypoints, &f.descriptors));
  f.extract_ms = clock.Ms();
  return f;
}

}  // namespace navmark::features
