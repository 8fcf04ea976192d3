// Position corrections (§3.6.1): a NED bias of the stored positions of a region, subtracted
// from each landmark in it, recorded with the landmarks it moved so that it can be undone.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "navmark/v1/maintenance.pb.h"
#include "server/store/connection.h"

namespace navmark::server::store {

// Moves every landmark inside `region` by -bias (NED, m) in one transaction and records it.
common::StatusOr<v1::Correction> ApplyCorrection(Connection& conn, const common::LonLatBox& region,
                                                 const Eigen::Vector3d& bias_ned,
                                                 const std::string& origin);
common::StatusOr<std::vector<v1::Correction>> ListCorrections(Connection& conn);
// Moves the landmarks the correction moved back by +bias; refused if already undone.
common::StatusOr<v1::Correction> UndoCorrection(Connection& conn, int id);

}  // namespace navmark::server::store
