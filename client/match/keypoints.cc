#include "client/match/keypoints.h"

#include <algorithm>
#include <numeric>

#include "client/match/hamming_knn.h"

namespace navmark::client::match {

ImageKeypoints StrongestKeypoints(const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc,
                                  size_t keep, const std::vector<bool>* admit) {
  std::vector<int> order(kps.size());
  std::iota(order.begin(), order.end(), 0);
  if (admit) {
    order.erase(std::remove_if(order.begin(), order.end(), [&](int i) { return !(*admit)[i]; }),
                order.end());
  }
  // Stable, so equal responses keep the detector's order and a frame is processed the same
  // way every time.
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return kps[a].response > kps[b].response; });
  if (order.size() > keep) order.resize(keep);
  ImageKeypoints out;
  out.descriptor_bytes = features::PaddedDescriptorBytes(desc.cols);
  out.pixel.reserve(order.size());
  for (int i : order) {
    out.pixel.emplace_back(kps[i].pt.x, kps[i].pt.y);
    out.size_px.push_back(kps[i].size);
    out.response.push_back(kps[i].response);
    features::AppendPadded(desc.ptr<uint8_t>(i), 1, desc.cols, &out.descriptors);
  }
  return out;
}

}  // namespace navmark::client::match
