// Generated orthoimagery for the benchmarks that need no real data: multi-scale smoothed noise
// (texture at every scale, like farmland), written as a north-up UTM 14N GeoTIFF.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace navmark::bench {

cv::Mat NoiseTexture(int width, int height, uint64_t seed);
// One grey band, pixel size `gsd` m, upper-left corner at (500000, 5200000).
bool WriteUtmGeoTiff(const std::string& path, const cv::Mat& grey, double gsd);

}  // namespace navmark::bench
