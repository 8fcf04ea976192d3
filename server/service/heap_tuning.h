// The process heap tuned for serving large replies: freed memory is kept for reuse instead of
// being handed back to the kernel after every reply (issue: serve a fleet).
#pragma once

#include <cstdint>

namespace navmark::server::service {

// Sets glibc's trim threshold to `keep_bytes` (M_TRIM_THRESHOLD). Why: each tile reply moves
// about 1 MB through gRPC's buffers; with glibc's default the heap tops are trimmed as soon as
// they are freed, and the next reply faults the same pages back in, zeroed, on every thread.
// Measured with bench_service (16 clients, k = 10,000, cached tiles): 291 tiles/s, p50 53 ms
// by default, 976 tiles/s, p50 15 ms kept, for about 140 MB more resident memory.
// Process-wide; call once at start, before the server's threads.
void KeepFreedHeapForReuse(int64_t keep_bytes = int64_t{256} << 20);

}  // namespace navmark::server::service
