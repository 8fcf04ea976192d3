#include "server/ingest/block_grid.h"

#include <algorithm>

namespace navmark::server::ingest {

std::vector<Block> MakeBlockGrid(int width, int height, int block_size, int overlap) {
  std::vector<Block> blocks;
  for (int y = 0; y < height; y += block_size) {
    for (int x = 0; x < width; x += block_size) {
      Block b;
      b.core = {x, y, std::min(block_size, width - x), std::min(block_size, height - y)};
      const int rx0 = std::max(0, x - overlap), ry0 = std::max(0, y - overlap);
      const int rx1 = std::min(width, x + b.core.width + overlap);
      const int ry1 = std::min(height, y + b.core.height + overlap);
      b.read = {rx0, ry0, rx1 - rx0, ry1 - ry0};
      blocks.push_back(b);
    }
  }
  return blocks;
}

}  // namespace navmark::server::ingest
