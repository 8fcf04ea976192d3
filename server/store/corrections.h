// Position corrections (§3.6.1): a NED bias of the stored positions of a region, subtracted
// from each landmark in it, recorded with the landmarks it moved so that it can be undone.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "navmark/v1/maintenance.pb.h"
#include "server/store/connection.h"

namespace navmark::server::store {

// A correction as asked for: where (a region, a reference source, or both), by how much.
struct CorrectionSpec {
  std::optional<common::LonLatBox> region;
  int source_id = 0;                                   // 0: every source in the region
  Eigen::Vector3d bias_ned = Eigen::Vector3d::Zero();  // stored minus true position, m
  std::string origin;                                  // where the estimate came from
};

// Checks a correction before the store is asked anything: a region within the globe or a
// source, a finite bias under 10 km, an origin of 1-1000 bytes. Returns the spec as it will be
// applied: bias components under a nanometre (subnormal numbers included) are zero, and a bias
// that is then zero is refused.
common::StatusOr<CorrectionSpec> CheckCorrection(CorrectionSpec spec);

// Moves landmarks by -bias (NED, m) in one transaction and records it, with each landmark's
// position before: those inside `region`, of source `source_id` when > 0 (then the region may
// be absent: all of the source's landmarks). Checked with CheckCorrection first.
common::StatusOr<v1::Correction> ApplyCorrection(Connection& conn, const CorrectionSpec& spec);
common::StatusOr<std::vector<v1::Correction>> ListCorrections(Connection& conn,
                                                              int64_t after_id = 0,
                                                              int limit = 1000000);
// Puts the landmarks the correction moved back where they were, bit for bit; refused if already
// undone, or while a later correction in force moved some of them again.
common::StatusOr<v1::Correction> UndoCorrection(Connection& conn, int id);

}  // namespace navmark::server::store
