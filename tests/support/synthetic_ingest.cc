#include "support/synthetic_ingest.h"

#include "server/ingest/ingest.h"
#include "support/raster_fixtures.h"

namespace navmark::testing {

common::Status IngestSyntheticOrthoimage(server::store::Connection& conn, const std::string& dir,
                                         int count, std::vector<int64_t>* ids) {
  GeoTiffSpec s;
  s.geotransform = {600000, 2, 0, 5250000, 0, -2};
  const std::string path = dir + "/o.tif";
  if (!WriteGeoTiff(path, MakeTexture(600, 600, 3), s))
    return common::Internal("cannot write " + path);
  server::ingest::IngestOptions io;
  io.raster = path;
  NAVMARK_RETURN_IF_ERROR(server::ingest::Ingest(conn, io).status());
  NAVMARK_ASSIGN_OR_RETURN(
      auto rows, conn.Query("SELECT id FROM landmarks ORDER BY id LIMIT " + std::to_string(count)));
  for (int r = 0; r < rows.rows(); ++r) ids->push_back(rows.Int(r, 0));
  return common::OkStatus();
}

}  // namespace navmark::testing
