#include "features/descriptor_padding.h"

#include <cstring>

namespace navmark::features {

void AppendPadded(const uint8_t* rows, size_t n, int bytes, std::vector<uint8_t>* out) {
  const int padded = PaddedDescriptorBytes(bytes);
  if (padded == bytes) {
    out->insert(out->end(), rows, rows + n * size_t(bytes));
    return;
  }
  const size_t at = out->size();
  out->resize(at + n * size_t(padded), 0);
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(out->data() + at + i * size_t(padded), rows + i * size_t(bytes), size_t(bytes));
  }
}

}  // namespace navmark::features
