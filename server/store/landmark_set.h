// A column-packed set of landmarks, as queries return them and as the wire carries them:
// one vector per field and all descriptors in one contiguous n x m byte buffer.
#pragma once

#include <cstdint>
#include <vector>

#include "common/descriptor_kind.h"

namespace navmark::server::store {

struct LandmarkSet {
  common::DescriptorKind kind = common::DescriptorKind::kBrisk;
  int descriptor_bytes = 0;
  std::vector<int64_t> id;
  std::vector<int32_t> source_id;
  std::vector<double> lat_deg, lon_deg, height_m;  // WGS-84, ellipsoidal height
  std::vector<float> sigma_h_m, sigma_v_m;
  std::vector<int64_t> base_tile;
  std::vector<float> abs_scale_m, orientation_deg, response;
  std::vector<uint8_t> navrank;
  std::vector<uint8_t> descriptors;  // size() * descriptor_bytes

  size_t size() const { return id.size(); }
  const uint8_t* descriptor(size_t i) const { return descriptors.data() + i * descriptor_bytes; }
};

}  // namespace navmark::server::store
