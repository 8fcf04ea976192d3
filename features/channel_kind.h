// Which per-pixel channels the template landmarks are correlated on: the choice a user makes
// between published methods (their terms differ: docs/operator.md, "Template landmarks").
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "common/status.h"

namespace navmark::features {

enum class ChannelKind {
  // Oriented gradients, CFOG (Ye et al., IEEE TGRS 2019): features/oriented_gradients.h.
  kCfog,
  // The gradient's orientation in the double-angle representation (Granlund 1978; Bigun and
  // Granlund 1987): features/orientation_tensor.h.
  kOrientation,
};

// "cfog" or "orientation".
std::string_view ChannelKindName(ChannelKind kind);
common::StatusOr<ChannelKind> ParseChannelKind(std::string_view name);

// The channels of `kind` for `grey` (8-bit) into `out`: CV_32FC(kGradientChannels), interleaved,
// unit length per pixel (less where the contrast is below `contrast_floor`), zero where `valid`
// (optional) is zero and next to it. Both kinds share this layout, so that matching and search
// are the same code for either.
// `support` (optional) receives where they are the image's (8-bit, 255): `valid` less the
// border next to an invalid pixel whose channels are zeroed. A correlation must leave the rest
// out rather than count its zeros as ground (client/match/template_matcher.h).
void ChannelImage(ChannelKind kind, const cv::Mat& grey, const cv::Mat& valid,
                  double contrast_floor, cv::Mat* out, cv::Mat* support = nullptr);
cv::Mat ChannelImage(ChannelKind kind, const cv::Mat& grey, const cv::Mat& valid = cv::Mat(),
                     double contrast_floor = 2.0);

}  // namespace navmark::features
