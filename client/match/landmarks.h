// The onboard form of landmarks and image keypoints that matching and fine tracking take:
// positions in ECEF, uncertainties, and descriptors padded to whole 64-bit words. Landmarks
// come from the wire's columns (v1::LandmarkColumns) through Append, the one conversion.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/status.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::match {

// Landmarks as the tracker uses them: positions in ECEF, uncertainties, descriptors.
struct Landmarks {
  std::vector<int64_t> id;
  std::vector<Eigen::Vector3d> ecef;
  std::vector<float> sigma_h_m, sigma_v_m, abs_scale_m;
  int descriptor_bytes = 0;          // padded to whole 64-bit words (PaddedDescriptorBytes)
  std::vector<uint8_t> descriptors;  // id.size() x descriptor_bytes
  size_t size() const { return id.size(); }
  // Appends a tile's columns; fails on inconsistent columns or another descriptor size.
  common::Status Append(const navmark::v1::LandmarkColumns& columns);
};

struct ImageKeypoints {
  std::vector<Eigen::Vector2d> pixel;
  std::vector<float> size_px, response;
  int descriptor_bytes = 0;  // padded to whole 64-bit words, as Landmarks'
  std::vector<uint8_t> descriptors;
  size_t size() const { return pixel.size(); }
};

}  // namespace navmark::client::match
