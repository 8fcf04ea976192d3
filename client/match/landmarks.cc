#include "client/match/landmarks.h"

#include "client/match/hamming_knn.h"
#include "common/geodesy.h"

namespace navmark::client::match {

common::Status Landmarks::Append(const navmark::v1::LandmarkColumns& c) {
  const int n = c.id_size();
  if (c.lat_deg_size() != n || c.lon_deg_size() != n || c.height_m_size() != n ||
      c.sigma_h_m_size() != n || c.sigma_v_m_size() != n || c.abs_scale_m_size() != n ||
      c.descriptors().size() != size_t(n) * c.descriptor_bytes()) {
    return common::DataLoss("landmark columns of different lengths: the tile is damaged");
  }
  if (n == 0) return common::OkStatus();
  const int padded = features::PaddedDescriptorBytes(int(c.descriptor_bytes()));
  if (descriptor_bytes != 0 && padded != descriptor_bytes) {
    return common::InvalidArgument("tiles mix descriptor sizes (" +
                                   std::to_string(descriptor_bytes) + " and " +
                                   std::to_string(c.descriptor_bytes()) + " bytes)");
  }
  descriptor_bytes = padded;
  for (int i = 0; i < n; ++i) {
    id.push_back(c.id(i));
    ecef.push_back(common::GeodeticToEcef(
        {common::DegToRad(c.lat_deg(i)), common::DegToRad(c.lon_deg(i)), c.height_m(i)}));
    sigma_h_m.push_back(c.sigma_h_m(i));
    sigma_v_m.push_back(c.sigma_v_m(i));
    abs_scale_m.push_back(c.abs_scale_m(i));
  }
  features::AppendPadded(reinterpret_cast<const uint8_t*>(c.descriptors().data()), size_t(n),
                         int(c.descriptor_bytes()), &descriptors);
  return common::OkStatus();
}

}  // namespace navmark::client::match
