// Copying landmarks between the wire's column form (v1::LandmarkColumns), the one place that
// knows every column: for binning a tile's landmarks into search cells and for merging the
// tiles under a frame.
#pragma once

#include "navmark/v1/tiles.pb.h"

namespace navmark::client::cache {

// Appends landmark `i` of `from` (every column) to `to`, which takes `from`'s descriptor size.
void AppendLandmarkRow(const v1::LandmarkColumns& from, int i, v1::LandmarkColumns* to);

}  // namespace navmark::client::cache
