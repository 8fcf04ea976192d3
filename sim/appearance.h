// The photometric side of a simulated camera (§2.4.2): optics blur (a Gaussian point-spread
// function), a sensor response (gain, offset, gamma), read-out noise (eq. 38-39),
// quantisation to 8 bits and, optionally, JPEG compression as a downlink would apply.
// Together with rendering from another year's orthoimage, this is the appearance change
// between the database and a flight.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "common/status.h"

namespace navmark::sim {

struct Appearance {
  double blur_sigma_px = 0;                // PSF, in camera pixels
  double gain = 1, offset = 0, gamma = 1;  // v' = 255 gain (v / 255)^gamma + offset
  double noise_mean = 0, noise_sigma = 0;  // eq. 38: grey levels
  int jpeg_quality = 0;                    // 1-100; 0 = none

  common::Status Validate() const;
  std::string Describe() const;
};

// Rendered CV_32F frame (grey 0-255, NaN = no data, shown black) -> the 8-bit frame the camera
// delivers. The noise is drawn from `seed`, so a flight is reproducible frame by frame.
cv::Mat ApplyAppearance(const cv::Mat& rendered, const Appearance& a, uint64_t seed);

}  // namespace navmark::sim
