// Splits a large raster into blocks read with an overlap (§3.4.2: the mosaic is too large for
// memory). Each block owns a core; the cores tile the image exactly, and a keypoint is kept
// only by the block whose core contains it, so a keypoint seen in two overlaps is stored once.
#pragma once

#include <vector>

#include "geodata/image_source.h"

namespace navmark::server::ingest {

struct Block {
  geodata::Window read;  // pixels read: the core grown by the overlap, clipped to the image
  geodata::Window core;  // pixels owned
  // Whether a keypoint at image coordinates (x, y) (OpenCV convention, pixel centres at
  // integers, relative to the whole image) belongs to this block.
  bool Owns(double x, double y) const {
    return x >= core.x0 - 0.5 && x < core.x0 + core.width - 0.5 && y >= core.y0 - 0.5 &&
           y < core.y0 + core.height - 0.5;
  }
};

std::vector<Block> MakeBlockGrid(int width, int height, int block_size, int overlap);

}  // namespace navmark::server::ingest
