#include "server/service/heap_tuning.h"

#include <malloc.h>

#include <algorithm>
#include <climits>

namespace navmark::server::service {

void KeepFreedHeapForReuse(int64_t keep_bytes) {
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::clamp<int64_t>(keep_bytes, 0, INT_MAX)));
}

}  // namespace navmark::server::service
