#include "server/store/corrections.h"

#include <cmath>
#include <cstdio>
#include <optional>

#include "common/geodesy.h"
#include "common/number_text.h"
#include "server/store/copy_binary.h"
#include "server/store/reference_sources.h"
#include "server/store/write_lock.h"

namespace navmark::server::store {
namespace {

using common::ExactText;

constexpr double kMaxBiasM = 10000;  // a bias beyond 10 km is a unit or sign mistake

// Shifts the given landmarks by `delta_ned` (m, at each landmark); their tiles' versions rise
// through the landmarks' update trigger. With `correction_id` > 0 each landmark's position and
// base tile before the move are recorded first, for an exact undo.
common::StatusOr<int64_t> Shift(Connection& conn, const std::string& select_sql,
                                const Params& params, const Eigen::Vector3d& delta_ned,
                                int correction_id) {
  NAVMARK_ASSIGN_OR_RETURN(auto rows, conn.Query(select_sql, params));
  NAVMARK_ASSIGN_OR_RETURN(const int zoom, BaseZoom(conn));
  NAVMARK_RETURN_IF_ERROR(
      conn.Execute("CREATE TEMP TABLE moved (id int8, lon float8, lat float8, h float8, tile int8) "
                   "ON COMMIT DROP"));
  CopyBinaryWriter copy(conn);
  NAVMARK_RETURN_IF_ERROR(copy.Begin("COPY moved FROM STDIN (FORMAT binary)"));
  for (int i = 0; i < rows.rows(); ++i) {
    const common::Geodetic p{common::DegToRad(rows.Double(i, 2)),
                             common::DegToRad(rows.Double(i, 1)), rows.Double(i, 3)};
    const common::Geodetic q = common::LocalNed(p).FromNed(delta_ned);
    const double lon = common::RadToDeg(q.lon), lat = common::RadToDeg(q.lat);
    NAVMARK_ASSIGN_OR_RETURN(auto tile, common::TileForLonLat(lon, lat, zoom));
    copy.StartRow(5);
    copy.Int8(rows.Int(i, 0));
    copy.Float8(lon);
    copy.Float8(lat);
    copy.Float8(q.height);
    copy.Int8(static_cast<int64_t>(common::PackTileId(tile)));
    NAVMARK_RETURN_IF_ERROR(copy.MaybeFlush());
  }
  NAVMARK_RETURN_IF_ERROR(copy.Finish());
  if (correction_id > 0) {
    NAVMARK_RETURN_IF_ERROR(conn.Execute(
        "INSERT INTO correction_landmarks (correction_id, landmark_id, old_position, "
        "old_base_tile) SELECT " +
        std::to_string(correction_id) +
        ", l.id, l.position, l.base_tile FROM landmarks l JOIN moved m ON m.id = l.id"));
  }
  NAVMARK_RETURN_IF_ERROR(conn.Execute(
      "UPDATE landmarks l SET position = ST_SetSRID(ST_MakePoint(m.lon, m.lat, m.h), 4326), "
      "base_tile = m.tile FROM moved m WHERE m.id = l.id"));
  NAVMARK_RETURN_IF_ERROR(conn.Execute("DROP TABLE moved"));
  return static_cast<int64_t>(rows.rows());
}

constexpr const char* kCorrectionColumns =
    "id, ST_XMin(region), ST_YMin(region), ST_XMax(region), ST_YMax(region), bias_north_m, "
    "bias_east_m, bias_down_m, origin, "
    "to_char(applied_at AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"'), "
    "coalesce(to_char(undone_at AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"'), ''), "
    "landmarks_moved, coalesce(source_id, 0)";

v1::Correction FromRow(const store::PgResult& r, int i) {
  v1::Correction c;
  c.set_id(static_cast<uint32_t>(r.Int(i, 0)));
  c.mutable_region()->set_west(r.Double(i, 1));
  c.mutable_region()->set_south(r.Double(i, 2));
  c.mutable_region()->set_east(r.Double(i, 3));
  c.mutable_region()->set_north(r.Double(i, 4));
  c.set_bias_north_m(r.Double(i, 5));
  c.set_bias_east_m(r.Double(i, 6));
  c.set_bias_down_m(r.Double(i, 7));
  c.set_origin(std::string(r.Text(i, 8)));
  c.set_applied_at(std::string(r.Text(i, 9)));
  c.set_undone_at(std::string(r.Text(i, 10)));
  c.set_landmarks_moved(static_cast<uint64_t>(r.Int(i, 11)));
  c.set_source_id(static_cast<uint32_t>(r.Int(i, 12)));
  return c;
}

common::StatusOr<v1::Correction> Load(Connection& conn, int id, bool lock) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn.Query(std::string("SELECT ") + kCorrectionColumns +
                                                  " FROM position_corrections WHERE id = $1" +
                                                  (lock ? " FOR UPDATE" : ""),
                                              {std::to_string(id)}));
  if (r.rows() == 0) return common::NotFound("there is no correction " + std::to_string(id));
  return FromRow(r, 0);
}

}  // namespace

common::StatusOr<CorrectionSpec> CheckCorrection(CorrectionSpec spec) {
  if (spec.region) {
    const common::LonLatBox& b = *spec.region;
    for (double v : {b.min_lon, b.min_lat, b.max_lon, b.max_lat}) {
      if (!std::isfinite(v))
        return common::InvalidArgument("the region's coordinates must be finite");
    }
    if (b.min_lon >= b.max_lon || b.min_lat >= b.max_lat || b.min_lon < -180 || b.max_lon > 180 ||
        b.min_lat < -90 || b.max_lat > 90) {
      return common::InvalidArgument(
          "the region must be west < east, south < north, within the globe");
    }
  } else if (spec.source_id <= 0) {
    return common::InvalidArgument(
        "give a region, a reference source, or both (a correction of the whole store is a "
        "mistake more often than not)");
  }
  if (spec.source_id < 0) return common::InvalidArgument("a source id is positive");
  const Eigen::Vector3d& bias = spec.bias_ned;
  if (!bias.allFinite() || bias.norm() > kMaxBiasM) {
    return common::InvalidArgument("the bias must be finite and under 10 km (got " +
                                   ExactText(bias.norm()) + " m): is it in metres?");
  }
  if (spec.origin.empty())
    return common::InvalidArgument("say where the correction comes from (origin)");
  if (spec.origin.size() > 1000) {
    return common::InvalidArgument("the origin is " + std::to_string(spec.origin.size()) +
                                   " bytes; say where the correction comes from in at most 1000");
  }
  // Below a nanometre is no correction: such components are zero (subnormal numbers included).
  for (int i = 0; i < 3; ++i) {
    if (std::abs(spec.bias_ned[i]) < 1e-9) spec.bias_ned[i] = 0;
  }
  if (spec.bias_ned.isZero())
    return common::InvalidArgument("the bias is zero: there is nothing to correct");
  return spec;
}

common::StatusOr<v1::Correction> ApplyCorrection(Connection& conn, const CorrectionSpec& asked) {
  NAVMARK_ASSIGN_OR_RETURN(const CorrectionSpec spec, CheckCorrection(asked));
  const std::optional<common::LonLatBox>& region = spec.region;
  const int source_id = spec.source_id;
  const Eigen::Vector3d& applied = spec.bias_ned;
  const std::string& origin = spec.origin;
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  NAVMARK_RETURN_IF_ERROR(LockLandmarkUpdates(conn));
  std::string env;
  if (region) {
    const common::LonLatBox& b = *region;
    env = "ST_MakeEnvelope(" + ExactText(b.min_lon) + ", " + ExactText(b.min_lat) + ", " +
          ExactText(b.max_lon) + ", " + ExactText(b.max_lat) + ", 4326)";
  }
  if (source_id > 0) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto src, conn.Query("SELECT ST_AsText(ST_Envelope(footprint)) FROM reference_sources "
                             "WHERE id = $1",
                             {std::to_string(source_id)}));
    if (src.rows() == 0) {
      return common::NotFound("there is no reference source " + std::to_string(source_id) +
                              " (`navmark db summary` lists them)");
    }
    // Without a region, the source's footprint: every landmark of the source.
    if (env.empty()) env = "ST_GeomFromText('" + std::string(src.Text(0, 0)) + "', 4326)";
  }
  NAVMARK_ASSIGN_OR_RETURN(
      auto ins, conn.Query("INSERT INTO position_corrections (region, bias_north_m, bias_east_m, "
                           "bias_down_m, origin, source_id) VALUES (" +
                               env + ", $1, $2, $3, $4, nullif($5::int, 0)) RETURNING id",
                           {ExactText(applied.x()), ExactText(applied.y()), ExactText(applied.z()),
                            origin, std::to_string(source_id)}));
  const int id = static_cast<int>(ins.Int(0, 0));
  // Subtract the bias: the landmarks move by -b in their local NED frames. Without a region the
  // source's landmarks all move, wherever they lie.
  std::string where = region ? "ST_Intersects(position, " + env + ")" : "true";
  if (source_id > 0) where += " AND source_id = " + std::to_string(source_id);
  NAVMARK_ASSIGN_OR_RETURN(
      const int64_t n,
      Shift(conn,
            "SELECT id, ST_X(position), ST_Y(position), ST_Z(position) FROM landmarks WHERE " +
                where + " FOR UPDATE",
            {}, -applied, id));
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("UPDATE position_corrections SET landmarks_moved = $2 WHERE id = $1",
                 {std::to_string(id), std::to_string(n)})
          .status());
  NAVMARK_ASSIGN_OR_RETURN(auto c, Load(conn, id, false));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return c;
}

common::StatusOr<std::vector<v1::Correction>> ListCorrections(Connection& conn, int64_t after_id,
                                                              int limit) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query(std::string("SELECT ") + kCorrectionColumns +
                             " FROM position_corrections WHERE id > $1 ORDER BY id LIMIT $2",
                         {std::to_string(after_id), std::to_string(limit)}));
  std::vector<v1::Correction> out;
  for (int i = 0; i < r.rows(); ++i) out.push_back(FromRow(r, i));
  return out;
}

common::StatusOr<v1::Correction> UndoCorrection(Connection& conn, int id) {
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  NAVMARK_RETURN_IF_ERROR(LockLandmarkUpdates(conn));
  NAVMARK_ASSIGN_OR_RETURN(auto c, Load(conn, id, /*lock=*/true));
  if (!c.undone_at().empty()) {
    return common::FailedPrecondition("correction " + std::to_string(id) +
                                      " was already undone at " + c.undone_at());
  }
  // Undo restores positions: a later correction in force over the same landmarks would be
  // undone with it, so corrections come off in the reverse order they went on.
  NAVMARK_ASSIGN_OR_RETURN(
      auto later,
      conn.Query("SELECT DISTINCT b.correction_id FROM correction_landmarks a "
                 "JOIN correction_landmarks b ON b.landmark_id = a.landmark_id "
                 "JOIN position_corrections p ON p.id = b.correction_id "
                 "WHERE a.correction_id = $1 AND b.correction_id > $1 AND p.undone_at IS NULL "
                 "ORDER BY 1 DESC",
                 {std::to_string(id)}));
  if (later.rows() > 0) {
    std::string ids;
    for (int i = 0; i < later.rows(); ++i) ids += (i ? ", " : "") + std::to_string(later.Int(i, 0));
    return common::FailedPrecondition("correction " + std::to_string(id) +
                                      " moved landmarks that later corrections still in force "
                                      "moved again: undo " +
                                      ids + " first");
  }
  // The positions and tiles recorded before the correction, bit for bit.
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("UPDATE landmarks l SET position = c.old_position, base_tile = c.old_base_tile "
                 "FROM correction_landmarks c WHERE c.correction_id = $1 AND "
                 "c.landmark_id = l.id AND c.old_position IS NOT NULL",
                 {std::to_string(id)})
          .status());
  // Corrections recorded before positions were kept (migration 0005): shift back by +b.
  const Eigen::Vector3d bias(c.bias_north_m(), c.bias_east_m(), c.bias_down_m());
  NAVMARK_RETURN_IF_ERROR(
      Shift(conn,
            "SELECT l.id, ST_X(l.position), ST_Y(l.position), ST_Z(l.position) FROM landmarks l "
            "JOIN correction_landmarks c ON c.landmark_id = l.id WHERE c.correction_id = $1 "
            "AND c.old_position IS NULL FOR UPDATE OF l",
            {std::to_string(id)}, bias, 0)
          .status());
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("UPDATE position_corrections SET undone_at = now() WHERE id = $1",
                 {std::to_string(id)})
          .status());
  NAVMARK_ASSIGN_OR_RETURN(c, Load(conn, id, false));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return c;
}

}  // namespace navmark::server::store
