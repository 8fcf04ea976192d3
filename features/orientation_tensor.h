// The gradient's orientation per pixel in the double-angle representation: the structure
// tensor J = G * (grad I grad I^T) (Forstner 1987; Bigun and Granlund 1987) without its trace,
// i.e. the vector (Jxx - Jyy, 2 Jxy) = |grad I|^2 (cos 2t, sin 2t) smoothed, whose angle is twice
// the edge's (Granlund 1978). Doubling the angle makes an edge and the same edge with its
// contrast reversed (a field bright one year, dark the next) one vector; smoothing the tensor
// rather than the angle keeps only orientations that agree around the pixel. A template
// channel descriptor for users who cannot use CFOG (features/oriented_gradients.h), in the
// same layout so that it is correlated by the same code.
#pragma once

#include <opencv2/core.hpp>

namespace navmark::features {

// How far a pixel's channels reach (the Sobel's and the 5 x 5 smoothing's support, px): next
// to an invalid pixel by this much, a pixel's channels are zeroed.
inline constexpr int kOrientationTensorReach = 3;

// CV_32FC(kGradientChannels) into `out` (its memory reused when the size fits), the size of
// `grey` (8-bit): channel b is the smoothed vector projected on the doubled direction b pi / 4
// (b pi / 8 doubled), so that the dot product of two pixels' channels is 4 times that of their
// double-angle vectors. Unit length per pixel, with `contrast_floor` (grey levels per pixel)
// keeping low contrast near zero; zero where `valid` (8-bit, optional) is zero and next to it.
// `support` (optional) receives where the channels are the image's (8-bit, 255).
void OrientationTensor(const cv::Mat& grey, const cv::Mat& valid, double contrast_floor,
                       cv::Mat* out, cv::Mat* support = nullptr);

}  // namespace navmark::features
