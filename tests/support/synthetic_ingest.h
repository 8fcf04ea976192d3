// A synthetic orthoimage (600 x 600 px of texture at 2 m, UTM) written into a test's folder and
// ingested, for tests that need landmarks in a store before they break something.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/store/connection.h"

namespace navmark::testing {

// Ingests it through `conn`; the first `count` landmark ids (in id order) into `ids`.
common::Status IngestSyntheticOrthoimage(server::store::Connection& conn, const std::string& dir,
                                         int count, std::vector<int64_t>* ids);

}  // namespace navmark::testing
