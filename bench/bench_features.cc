#include "bench_features.h"

#include <algorithm>
#include <opencv2/features2d.hpp>

namespace navmark::bench {

Features DetectTiled(const cv::Mat& grey, size_t keep, int threshold) {
  const int tile = 1024, pad = 32;
  std::vector<cv::Rect> tiles;
  for (int y = 0; y < grey.rows; y += tile)
    for (int x = 0; x < grey.cols; x += tile) tiles.emplace_back(x, y, tile, tile);
  std::vector<Features> per(tiles.size());
  cv::parallel_for_(cv::Range(0, int(tiles.size())), [&](const cv::Range& r) {
    auto brisk = cv::BRISK::create(threshold);
    for (int t = r.start; t < r.end; ++t) {
      const cv::Rect core = tiles[size_t(t)] & cv::Rect(0, 0, grey.cols, grey.rows);
      const cv::Rect outer =
          cv::Rect(core.x - pad, core.y - pad, core.width + 2 * pad, core.height + 2 * pad) &
          cv::Rect(0, 0, grey.cols, grey.rows);
      std::vector<cv::KeyPoint> kp;
      cv::Mat d;
      brisk->detectAndCompute(grey(outer), cv::noArray(), kp, d);
      Features& f = per[size_t(t)];
      for (size_t i = 0; i < kp.size(); ++i) {
        const cv::Point2f p = kp[i].pt + cv::Point2f(float(outer.x), float(outer.y));
        if (!core.contains(cv::Point(int(p.x), int(p.y)))) continue;
        kp[i].pt = p;
        f.kp.push_back(kp[i]);
        f.desc.push_back(d.row(int(i)));
      }
    }
  });
  Features all;
  for (Features& f : per) {
    all.kp.insert(all.kp.end(), f.kp.begin(), f.kp.end());
    if (!f.desc.empty()) all.desc.push_back(f.desc);
  }
  std::vector<int> idx(all.kp.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
  keep = std::min(keep, idx.size());
  std::partial_sort(idx.begin(), idx.begin() + ptrdiff_t(keep), idx.end(), [&](int a, int b) {
    return all.kp[size_t(a)].response > all.kp[size_t(b)].response;
  });
  Features out;
  out.desc.create(int(keep), all.desc.cols, CV_8U);
  for (size_t i = 0; i < keep; ++i) {
    out.kp.push_back(all.kp[size_t(idx[i])]);
    all.desc.row(idx[i]).copyTo(out.desc.row(int(i)));
  }
  return out;
}

}  // namespace navmark::bench
