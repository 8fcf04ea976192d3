#include "client/cache/landmark_columns.h"

namespace navmark::client::cache {

void AppendLandmarkRow(const v1::LandmarkColumns& from, int i, v1::LandmarkColumns* to) {
  to->add_id(from.id(i));
  to->add_lat_deg(from.lat_deg(i));
  to->add_lon_deg(from.lon_deg(i));
  to->add_height_m(from.height_m(i));
  to->add_abs_scale_m(from.abs_scale_m(i));
  to->add_orientation_deg(from.orientation_deg(i));
  to->add_response(from.response(i));
  to->mutable_navrank()->push_back(from.navrank()[i]);
  to->add_sigma_h_m(from.sigma_h_m(i));
  to->add_sigma_v_m(from.sigma_v_m(i));
  // Source ids are optional on the wire (older servers send none): kept only while every row
  // so far had one, so the column never misaligns.
  if (from.source_id_size() == from.id_size() && to->source_id_size() + 1 == to->id_size())
    to->add_source_id(from.source_id(i));
  to->set_descriptor_bytes(from.descriptor_bytes());
  to->mutable_descriptors()->append(from.descriptors(), size_t(i) * from.descriptor_bytes(),
                                    from.descriptor_bytes());
}

}  // namespace navmark::client::cache
