#include "server/ingest/block_grid.h"

#include <gtest/gtest.h>

#include <vector>

namespace navmark::server::ingest {
namespace {

TEST(BlockGrid, CoresTileTheImageExactlyOnce) {
  const int w = 1000, h = 700;
  const auto blocks = MakeBlockGrid(w, h, 256, 40);
  EXPECT_EQ(blocks.size(), 4u * 3u);
  std::vector<int> owners(static_cast<size_t>(w) * h, 0);
  for (const auto& b : blocks) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) owners[static_cast<size_t>(y) * w + x] += b.Owns(x, y);
    }
    // Sub-pixel positions at the core edge belong to one side only.
    EXPECT_TRUE(b.Owns(b.core.x0 - 0.5, b.core.y0 - 0.5));
    EXPECT_FALSE(b.Owns(b.core.x0 + b.core.width - 0.5, b.core.y0));
  }
  for (int c : owners) ASSERT_EQ(c, 1);
}

TEST(BlockGrid, ReadWindowIsCoreGrownByOverlapAndClipped) {
  const auto blocks = MakeBlockGrid(1000, 700, 256, 40);
  for (const auto& b : blocks) {
    EXPECT_EQ(b.read.x0, std::max(0, b.core.x0 - 40));
    EXPECT_EQ(b.read.y0, std::max(0, b.core.y0 - 40));
    EXPECT_EQ(b.read.x0 + b.read.width, std::min(1000, b.core.x0 + b.core.width + 40));
    EXPECT_EQ(b.read.y0 + b.read.height, std::min(700, b.core.y0 + b.core.height + 40));
  }
}

}  // namespace
}  // namespace navmark::server::ingest
