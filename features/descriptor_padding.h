// Binary descriptors padded to whole 64-bit words, the form every Hamming kernel on board
// takes (client/match/hamming_knn.h, client/match/hamming_blocks.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace navmark::features {

// The Hamming kernels work on whole 64-bit words: a descriptor whose size is not a multiple of
// 8 bytes (AKAZE's 486-bit MLDB is 61 bytes) is zero-padded on both sides, which leaves every
// distance unchanged.
inline int PaddedDescriptorBytes(int bytes) { return (bytes + 7) / 8 * 8; }
// Appends `n` descriptors of `bytes` bytes to `out`, each padded to PaddedDescriptorBytes.
void AppendPadded(const uint8_t* rows, size_t n, int bytes, std::vector<uint8_t>* out);

}  // namespace navmark::features
