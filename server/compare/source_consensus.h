// Each source's offset from the consensus of the sources it overlaps, from the offsets measured
// between pairs (source_comparison.h): a least-squares network adjustment, as a survey
// adjusts the height differences of its levelling loops, with the sources' mean as the datum
// (the pairs tell only differences). Three years that agree but for one show that one.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/store/source_offsets.h"

namespace navmark::server::compare {

struct SourceShift {
  int source_id = 0;
  int component = 0;  // sources linked by measured pairs share a component (its smallest id)
  int pairs = 0;      // measured pairs it is in
  Eigen::Vector2d north_east = Eigen::Vector2d::Zero();  // its offset from the consensus, m
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();       // from the pairs' sigmas alone
  // The largest disagreement (m) of a pair it is in with the adjusted offsets: 0 when every
  // pair closes, large when its loops do not (a pair measured wrong, or imagery that warps).
  double misclosure_m = 0;
};

// One row per source of `offsets`, ordered by id. Each pair weighs by the inverse of its
// sigma squared (per axis, floored at 5 cm, so that a pair of the same image ingested twice
// does not outweigh the network); each component's mean offset is zero.
std::vector<SourceShift> SourceConsensus(const std::vector<store::SourceOffset>& offsets);

}  // namespace navmark::server::compare
