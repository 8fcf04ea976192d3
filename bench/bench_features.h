// BRISK keypoints of a large image for the search benchmarks: detected in overlapping 1024 px
// tiles on all cores (a 64 Mpx world in ~15 s), the strongest `keep` by response.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace navmark::bench {

struct Features {
  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
};

// `threshold` is BRISK's FAST threshold (30: OpenCV's and ingest's default; lower finds more).
Features DetectTiled(const cv::Mat& grey, size_t keep, int threshold);

}  // namespace navmark::bench
