// Image keypoints as the tracker takes them, from OpenCV's detector output: the `keep`
// strongest by response (optionally only those a mask admits), with their descriptors.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "client/match/landmarks.h"

namespace navmark::client::match {

ImageKeypoints StrongestKeypoints(const std::vector<cv::KeyPoint>& keypoints,
                                  const cv::Mat& descriptors, size_t keep,
                                  const std::vector<bool>* admit = nullptr);

}  // namespace navmark::client::match
