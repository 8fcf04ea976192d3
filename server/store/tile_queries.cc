#include "server/store/tile_queries.h"

#include "common/number_text.h"

namespace navmark::server::store {

common::StatusOr<TileVersion> VersionOfTiles(Connection& conn, const common::TileIdRange& range) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto v, conn.Query("SELECT coalesce(sum(version), 0), count(*) FROM tile_versions "
                         "WHERE base_tile >= $1 AND base_tile < $2",
                         {std::to_string(range.first), std::to_string(range.end)}));
  return TileVersion{v.Int(0, 0), v.Int(0, 1)};
}

common::StatusOr<std::vector<int>> BoxesTouchingPolygon(
    Connection& conn, const std::string& wkt, const std::vector<common::LonLatBox>& boxes) {
  NAVMARK_ASSIGN_OR_RETURN(auto valid,
                           conn.Query("SELECT ST_IsValid(ST_GeomFromText($1, 4326))", {wkt}));
  if (valid.Text(0, 0) != "t") {
    return common::InvalidArgument(
        "the polygon is not valid: give a simple ring without self-intersections");
  }
  std::string w = "{", s = "{", e = "{", n = "{";
  for (size_t i = 0; i < boxes.size(); ++i) {
    const auto& b = boxes[i];
    const char* sep = i ? "," : "";
    w += sep + common::ExactText(b.min_lon), s += sep + common::ExactText(b.min_lat);
    e += sep + common::ExactText(b.max_lon), n += sep + common::ExactText(b.max_lat);
  }
  NAVMARK_ASSIGN_OR_RETURN(
      auto hit,
      conn.Query("SELECT i FROM unnest($1::float8[], $2::float8[], $3::float8[], "
                 "$4::float8[]) WITH ORDINALITY AS u(w, s, e, n, i) WHERE ST_Intersects("
                 "ST_MakeEnvelope(w, s, e, n, 4326), ST_GeomFromText($5, 4326)) ORDER BY i",
                 {w + "}", s + "}", e + "}", n + "}", wkt}));
  std::vector<int> out;
  out.reserve(size_t(hit.rows()));
  for (int i = 0; i < hit.rows(); ++i) out.push_back(int(hit.Int(i, 0) - 1));
  return out;
}

}  // namespace navmark::server::store
