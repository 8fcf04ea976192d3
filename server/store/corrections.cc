#include "server/store/corrections.h"

#include <cmath>
#include <cstdio>

#include "common/geodesy.h"
#include "common/number_text.h"
#include "server/store/copy_binary.h"
#include "server/store/reference_sources.h"

namespace navmark::server::store {
namespace {

using common::ExactText;

constexpr double kMaxBiasM = 10000;  // a bias beyond 10 km is a unit or sign mistake

// Shifts the given landmarks by `delta_ned` (m, at each landmark) and refreshes their tiles.
common::StatusOr<int64_t> Shift(Connection& conn, const std::string& select_sql,
                                const Params& params, const Eigen::Vector3d& delta_ned,
                                int correction_id, bool record) {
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
  NAVMARK_RETURN_IF_ERROR(conn.Execute(
      "UPDATE landmarks l SET position = ST_SetSRID(ST_MakePoint(m.lon, m.lat, m.h), 4326), "
      "base_tile = m.tile FROM moved m WHERE m.id = l.id"));
  if (record) {
    NAVMARK_RETURN_IF_ERROR(
        conn.Execute("INSERT INTO correction_landmarks (correction_id, landmark_id) "
                     "SELECT " +
                     std::to_string(correction_id) + ", id FROM moved"));
  }
  NAVMARK_RETURN_IF_ERROR(conn.Execute("DROP TABLE moved"));
  return static_cast<int64_t>(rows.rows());
}

constexpr const char* kCorrectionColumns =
    "id, ST_XMin(region), ST_YMin(region), ST_XMax(region), ST_YMax(region), bias_north_m, "
    "bias_east_m, bias_down_m, origin, "
    "to_char(applied_at AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"'), "
    "coalesce(to_char(undone_at AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"'), ''), "
    "landmarks_moved";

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

common::StatusOr<v1::Correction> ApplyCorrection(Connection& conn, const common::LonLatBox& b,
                                                 const Eigen::Vector3d& bias,
                                                 const std::string& origin) {
  for (double v : {b.min_lon, b.min_lat, b.max_lon, b.max_lat}) {
    if (!std::isfinite(v))
      return common::InvalidArgument("the region's coordinates must be finite");
  }
  if (b.min_lon >= b.max_lon || b.min_lat >= b.max_lat || b.min_lon < -180 || b.max_lon > 180 ||
      b.min_lat < -90 || b.max_lat > 90) {
    return common::InvalidArgument(
        "the region must be west < east, south < north, within the globe");
  }
  if (!bias.allFinite() || bias.norm() > kMaxBiasM) {
    return common::InvalidArgument("the bias must be finite and under 10 km (got " +
                                   ExactText(bias.norm()) + " m): is it in metres?");
  }
  if (origin.empty())
    return common::InvalidArgument("say where the correction comes from (origin)");
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  const std::string env = "ST_MakeEnvelope(" + ExactText(b.min_lon) + ", " + ExactText(b.min_lat) +
                          ", " + ExactText(b.max_lon) + ", " + ExactText(b.max_lat) + ", 4326)";
  NAVMARK_ASSIGN_OR_RETURN(
      auto ins,
      conn.Query("INSERT INTO position_corrections (region, bias_north_m, bias_east_m, "
                 "bias_down_m, origin) VALUES (" +
                     env + ", $1, $2, $3, $4) RETURNING id",
                 {ExactText(bias.x()), ExactText(bias.y()), ExactText(bias.z()), origin}));
  const int id = static_cast<int>(ins.Int(0, 0));
  // Subtract the bias: the landmarks move by -b in their local NED frames.
  NAVMARK_ASSIGN_OR_RETURN(
      const int64_t n,
      Shift(conn,
            "SELECT id, ST_X(position), ST_Y(position), ST_Z(position) FROM landmarks "
            "WHERE ST_Intersects(position, " +
                env + ") FOR UPDATE",
            {}, -bias, id, /*record=*/true));
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("UPDATE position_corrections SET landmarks_moved = $2 WHERE id = $1",
                 {std::to_string(id), std::to_string(n)})
          .status());
  NAVMARK_ASSIGN_OR_RETURN(auto c, Load(conn, id, false));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return c;
}

common::StatusOr<std::vector<v1::Correction>> ListCorrections(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn.Query(std::string("SELECT ") + kCorrectionColumns +
                                              " FROM position_corrections ORDER BY id"));
  std::vector<v1::Correction> out;
  for (int i = 0; i < r.rows(); ++i) out.push_back(FromRow(r, i));
  return out;
}

common::StatusOr<v1::Correction> UndoCorrection(Connection& conn, int id) {
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  NAVMARK_ASSIGN_OR_RETURN(auto c, Load(conn, id, /*lock=*/true));
  if (!c.undone_at().empty()) {
    return common::FailedPrecondition("correction " + std::to_string(id) +
                                      " was already undone at " + c.undone_at());
  }
  const Eigen::Vector3d bias(c.bias_north_m(), c.bias_east_m(), c.bias_down_m());
  NAVMARK_RETURN_IF_ERROR(
      Shift(conn,
            "SELECT l.id, ST_X(l.position), ST_Y(l.position), ST_Z(l.position) FROM landmarks l "
            "JOIN correction_landmarks c ON c.landmark_id = l.id WHERE c.correction_id = $1 "
            "FOR UPDATE OF l",
            {std::to_string(id)}, bias, id, /*record=*/false)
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
