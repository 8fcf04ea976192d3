// `navmark db compare-sources`: every pair of overlapping template sources in the store
// measured against each other (template_offset.h) and the result kept in the store
// (store/source_offsets.h). Two years of imagery over the same ground that disagree by metres
// are where a calibration flight (§5.3.2) pays, and where an aircraft's fixes will be off by
// that much whichever year its map holds.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "server/compare/template_offset.h"
#include "server/store/source_offsets.h"

namespace navmark::server::compare {

struct CompareOptions {
  int samples = 2000;    // source A's templates correlated per pair, spread over the overlap
  int min_matched = 20;  // fewer matches than this: the pair is reported, not stored
  int only_source = 0;   // > 0: only the pairs with this source
  OffsetOptions offset;
};

struct PairComparison {
  store::OverlappingSources pair;
  store::SourceOffset offset;  // offset.matched < min_matched: not stored
  bool stored = false;
  std::string note;  // why it was not stored
};

// Compares every overlapping pair and stores each pair's offset (replacing an earlier one).
// `progress` (optional) hears of each pair as it starts (index, count, the pair).
common::StatusOr<std::vector<PairComparison>> CompareSources(
    store::Connection& conn, const CompareOptions& options,
    const std::function<void(int, int, const store::OverlappingSources&)>& progress = {});

}  // namespace navmark::server::compare
