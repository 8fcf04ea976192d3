#include "features/channel_kind.h"

#include "features/orientation_tensor.h"
#include "features/oriented_gradients.h"

namespace navmark::features {

std::string_view ChannelKindName(ChannelKind kind) {
  switch (kind) {
    case ChannelKind::kCfog:
      return "cfog";
    case ChannelKind::kOrientation:
      return "orientation";
  }
  return "cfog";
}

common::StatusOr<ChannelKind> ParseChannelKind(std::string_view name) {
  if (name == "cfog") return ChannelKind::kCfog;
  if (name == "orientation") return ChannelKind::kOrientation;
  return common::InvalidArgument("unknown template channels '" + std::string(name) +
                                 "': use cfog (oriented gradients, Ye et al. 2019) or "
                                 "orientation (the double-angle gradient orientation)");
}

void ChannelImage(ChannelKind kind, const cv::Mat& grey, const cv::Mat& valid,
                  double contrast_floor, cv::Mat* out, cv::Mat* support) {
  if (kind == ChannelKind::kOrientation) {
    OrientationTensor(grey, valid, contrast_floor, out, support);
  } else {
    OrientedGradients(grey, valid, contrast_floor, out, support);
  }
}

cv::Mat ChannelImage(ChannelKind kind, const cv::Mat& grey, const cv::Mat& valid,
                     double contrast_floor) {
  cv::Mat out;
  ChannelImage(kind, grey, valid, contrast_floor, &out);
  return out;
}

}  // namespace navmark::features
