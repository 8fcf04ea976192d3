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

namespace {

// OpenCV's BRISK places the keypoints of a pyramid layer whose size does not divide evenly
// (the two-thirds layers of an image whose side is not a multiple of 3, the half layers of one
// that is odd there) up to 0.4-0.8 px left of or above where they are (measured on blobs at
// known sub-pixel centres: 0.26-0.47 px on average over 640 x 480, 934 x 724 and 2,240 px
// images, 0.07-0.17 px once padded). Padding the image on the right and at the bottom to a
// multiple of 12 (two halvings and a two-thirds: the pyramid's three octaves) moves no
// coordinate and makes every layer divide evenly.
constexpr int kBriskPyramidMultiple = 12;

// ORB's pyramid: each level 1.2 times coarser, resized to a whole number of pixels. OpenCV maps
// a level's keypoint to the image by its nominal scale alone, p s, while the level's pixel
// centres at integers map as (p + 0.5) w - 0.5 with w the image's size over the level's: every
// keypoint of level L lay about 0.5 (1.2^L - 1) px left of and above where it is (0.5 px on
// average over blobs; 0.03-0.14 px once placed right).
constexpr float kOrbScaleFactor = 1.2f;
void PlaceOrbLevels(int width, int height, std::vector<cv::KeyPoint>* keypoints) {
  for (cv::KeyPoint& k : *keypoints) {
    if (k.octave <= 0) continue;
    const double s = std::pow(double(kOrbScaleFactor), k.octave);
    const double wx = width / double(std::lround(width / s)),
                 wy = height / double(std::lround(height / s));
    k.pt.x = float((k.pt.x / s + 0.5) * wx - 0.5);
    k.pt.y = float((k.pt.y / s + 0.5) * wy - 0.5);
  }
}

// BRISK's own border: the reach of its sampling pattern at a keypoint's size, in pixels, as
// OpenCV computes it before describing (brisk.cpp: the pattern's scale index from the size
// over 0.6 of the basic size 12, 64 scales over a range of 30, the outer ring's radius 0.85 x
// 10.8 plus its smoothing sigma 1.3 x radius x sin(pi / 20), rounded up, plus one).
int BriskBorder(float size) {
  constexpr double kScales = 64, kRange = 30, kBasic06 = 12 * 0.6, kRadius = 0.85 * 10.8;
  const double lb_range = std::log2(kRange);
  int scale = std::max(0, static_cast<int>(kScales / lb_range * std::log2(size / kBasic06) + 0.5));
  scale = std::min(scale, static_cast<int>(kScales) - 1);
  const double s = std::pow(2.0, scale * lb_range / kScales);
  const double sigma = 1.3 * s * kRadius * std::sin(3.14159265358979323846 / 20);
  return static_cast<int>(std::ceil(s * kRadius + sigma)) + 1;
}

// Keypoints that BRISK would have dropped at the image's right or bottom edge (their pattern
// reaches into the padding): dropped, so that padding changes where keypoints lie and nothing
// else.
void DropPadded(int width, int height, std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors) {
  std::vector<int> keep;
  for (int i = 0; i < static_cast<int>(keypoints->size()); ++i) {
    const cv::KeyPoint& k = (*keypoints)[size_t(i)];
    const int border = BriskBorder(k.size);
    if (k.pt.x < width - border && k.pt.y < height - border) keep.push_back(i);
  }
  if (keep.size() == keypoints->size()) return;
  std::vector<cv::KeyPoint> kept;
  cv::Mat rows(static_cast<int>(keep.size()), descriptors->cols, descriptors->type());
  for (size_t j = 0; j < keep.size(); ++j) {
    kept.push_back((*keypoints)[size_t(keep[j])]);
    descriptors->row(keep[j]).copyTo(rows.row(static_cast<int>(j)));
  }
  *keypoints = std::move(kept);
  *descriptors = rows;
}

}  // namespace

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
      d.impl_ = cv::ORB::create(std::max(500, max_features_hint), kOrbScaleFactor, 8, 31, 0, 2,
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
    const int pad_x =
        (kBriskPyramidMultiple - grey.cols % kBriskPyramidMultiple) % kBriskPyramidMultiple;
    const int pad_y =
        (kBriskPyramidMultiple - grey.rows % kBriskPyramidMultiple) % kBriskPyramidMultiple;
    if (kind_ == DescriptorKind::kBrisk && (pad_x > 0 || pad_y > 0) && !grey.empty()) {
      cv::Mat padded, padded_mask;
      cv::copyMakeBorder(grey, padded, 0, pad_y, 0, pad_x, cv::BORDER_REFLECT_101);
      if (!mask.empty()) {
        cv::copyMakeBorder(mask, padded_mask, 0, pad_y, 0, pad_x, cv::BORDER_CONSTANT, 0);
      }
      impl_->detectAndCompute(padded, padded_mask, *keypoints, *descriptors);
      if (!keypoints->empty() && descriptors->rows == static_cast<int>(keypoints->size())) {
        DropPadded(grey.cols, grey.rows, keypoints, descriptors);
      }
    } else {
      impl_->detectAndCompute(grey, mask, *keypoints, *descriptors);
      if (kind_ == DescriptorKind::kOrb) PlaceOrbLevels(grey.cols, grey.rows, keypoints);
    }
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
