#include "features/feature_detector.h"

#include <map>
#include <utility>

#include "common/stopwatch.h"

namespace navmark::features {
using common::DescriptorKind;

common::StatusOr<FeatureDetector> FeatureDetector::Create(DescriptorKind kind,
                                                          int max_features_hint) {
  FeatureDetector d;
  d.kind_ = kind;
  switch (kind) {
    case DescriptorKind::kBrisk:
      d.impl_ = cv::BRISK::create();
      break;
    case DescriptorKind::kOrb:
      d.impl_ = cv::ORB::create(std::max(500, max_features_hint));
      break;
    case DescriptorKind::kAkaze:
      d.impl_ = cv::AKAZE::create();
      break;
    case DescriptorKind::kSift:
      d.impl_ = cv::SIFT::create();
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
