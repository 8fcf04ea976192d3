// Oriented-gradient channels of an image (CFOG: Ye et al., "Fast and robust matching for
// multimodal remote sensing image registration", IEEE TGRS 2019): per pixel, the gradient's
// magnitude along kChannels directions over half a turn, smoothed in space and across
// direction, and normalised to unit length. They keep field edges, roads and shelterbelts and
// drop their brightness: a field that turns from bright to dark between two years flips the
// gradient's sign, not its line, which binary descriptors (BRISK, ORB) cannot survive.
#pragma once

#include <opencv2/core.hpp>

namespace navmark::features {

inline constexpr int kGradientChannels = 8;
// How far a pixel's channels reach (the Sobel's and the smoothing's support, px): next to an
// invalid pixel by this much, a pixel's channels are zeroed.
inline constexpr int kOrientedGradientsReach = 2;

// CV_32FC(kGradientChannels), the size of `grey` (8-bit), the channels of a pixel
// interleaved (a row of channels is contiguous, as correlation reads it). Pixels where
// `valid` (8-bit, optional) is zero, and their neighbours, get all-zero channels so that a
// frame's border or a masked area does not correlate. `contrast_floor` (grey levels per
// pixel) keeps flat areas, where the direction is only noise, near zero after normalisation.
cv::Mat OrientedGradients(const cv::Mat& grey, const cv::Mat& valid = cv::Mat(),
                          double contrast_floor = 2.0);
// The same into `out`, whose memory is reused when it already has the right size and type
// (a frame's channels are megabytes: fresh pages cost more than the arithmetic); `support`
// (optional) receives where the channels are the image's (8-bit, 255; all of it without
// `valid`).
void OrientedGradients(const cv::Mat& grey, const cv::Mat& valid, double contrast_floor,
                       cv::Mat* out, cv::Mat* support = nullptr);

// What a channel image hands out as its support: `eroded` (the valid mask less the channels'
// reach), or all of an image of `size` when there was no mask. Nothing without `support`.
void HandOutSupport(const cv::Mat& eroded, cv::Size size, cv::Mat* support);

}  // namespace navmark::features
