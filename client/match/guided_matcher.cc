#include "client/match/guided_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "client/match/hamming_knn.h"

namespace navmark::client::match {

std::vector<GuidedMatch> MatchAroundProjections(const ImageKeypoints& kp, const Landmarks& lm,
                                                const std::vector<int32_t>& visible,
                                                const std::vector<Eigen::Vector2d>& proj,
                                                const GuidedMatchOptions& o) {
  // Bucket the projections in cells of the radius, then match each keypoint against the
  // landmarks within the radius.
  const double r = o.radius_px;
  const int gw = std::max(1, int(std::ceil(o.width / r))),
            gh = std::max(1, int(std::ceil(o.height / r)));
  std::vector<std::vector<int32_t>> grid(size_t(gw) * gh);
  for (size_t v = 0; v < visible.size(); ++v) {
    const int gx = std::clamp(int(proj[v].x() / r), 0, gw - 1),
              gy = std::clamp(int(proj[v].y() / r), 0, gh - 1);
    grid[size_t(gy) * gw + gx].push_back(int32_t(v));
  }
  const int bytes = lm.descriptor_bytes;
  std::vector<uint8_t> scratch;
  std::vector<int32_t> cand;
  std::unordered_map<int32_t, GuidedMatch> best_for_landmark;
  for (size_t i = 0; i < kp.size(); ++i) {
    const Eigen::Vector2d& p = kp.pixel[i];
    const int gx = std::clamp(int(p.x() / r), 0, gw - 1),
              gy = std::clamp(int(p.y() / r), 0, gh - 1);
    cand.clear();
    for (int y = std::max(0, gy - 1); y <= std::min(gh - 1, gy + 1); ++y) {
      for (int x = std::max(0, gx - 1); x <= std::min(gw - 1, gx + 1); ++x) {
        for (int32_t v : grid[size_t(y) * gw + x]) {
          if ((proj[v] - p).squaredNorm() <= r * r) cand.push_back(v);
        }
      }
    }
    if (cand.size() < 2) continue;  // no second neighbour: the ratio test cannot be applied
    scratch.resize(cand.size() * bytes);
    for (size_t c = 0; c < cand.size(); ++c) {
      std::memcpy(&scratch[c * bytes], &lm.descriptors[size_t(visible[cand[c]]) * bytes], bytes);
    }
    const TwoNearest nn =
        NearestTwo(&kp.descriptors[i * bytes], scratch.data(), cand.size(), bytes);
    if (nn.first < 0 || nn.d0 > o.max_hamming || !(nn.d0 < o.ratio * nn.d1)) continue;
    const int32_t j = visible[cand[nn.first]];
    auto it = best_for_landmark.find(j);
    if (it == best_for_landmark.end() || nn.d0 < it->second.d0) {
      best_for_landmark[j] = {int32_t(i), j, nn.d0};
    }
  }
  std::vector<GuidedMatch> matches;
  matches.reserve(best_for_landmark.size());
  for (const auto& [j, m] : best_for_landmark) matches.push_back(m);
  std::sort(matches.begin(), matches.end(),
            [](const GuidedMatch& a, const GuidedMatch& b) { return a.landmark < b.landmark; });
  return matches;
}

}  // namespace navmark::client::match
