#include "server/store/landmark_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "common/stopwatch.h"

namespace navmark::server::store {
namespace {

// Eq. 80 for never-classified landmarks, by the SQL function of migration 0002 (the one
// definition, shared with the recompute, that rounds as common::NavRank does).
std::string NavRankSql(const common::NavRankThresholds& t, const std::string& r_max_sql) {
  return "navmark_navrank(response, " + r_max_sql + ", NULL, NULL, NULL, " +
         std::to_string(t.tau_r0) + ", " + std::to_string(t.tau_r1) + ", " +
         std::to_string(t.tau_r2) + ", " + std::to_string(t.tau_max) + ")";
}

// PostgreSQL's order for float4 and float8: NaN above every number and equal to itself.
template <typename F>
bool PgLess(F a, F b) {
  if (std::isnan(a)) return false;
  return std::isnan(b) || a < b;
}

// An unsigned integer whose ascending order is PostgreSQL's descending order of float4: NaN
// first, then +inf down to -inf, with -0 equal to +0.
uint32_t DescendingOrder(float f) {
  if (std::isnan(f)) return 0;
  if (f == 0) f = 0;  // -0
  uint32_t u;
  std::memcpy(&u, &f, 4);
  const uint32_t ascending = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
  return ~ascending;  // +inf gives 0x007fffff, above NaN's 0
}
// An index or key dropped for a first load, and the statement that builds it again.
struct Rebuild {
  std::string what, sql;
};

// Drops the secondary indexes and the primary key of `landmarks`. Their definitions are read
// back from the catalogue, so migrations stay the only owner.
StatusOr<std::vector<Rebuild>> DropIndexesAndKey(Connection& conn) {
  std::vector<Rebuild> out;
  NAVMARK_ASSIGN_OR_RETURN(
      auto defs, conn.Query("SELECT i.relname, pg_get_indexdef(x.indexrelid) FROM pg_index x "
                            "JOIN pg_class i ON i.oid = x.indexrelid "
                            "WHERE x.indrelid = 'landmarks'::regclass AND NOT x.indisprimary "
                            "AND NOT x.indisunique ORDER BY i.relname"));
  for (int i = 0; i < defs.rows(); ++i) {
    // A partitioned index reads back as "ON ONLY landmarks", which would build the parent
    // alone, left invalid; without ONLY it is built on every partition (migration 0008).
    const std::string name(defs.Text(i, 0));
    std::string def(defs.Text(i, 1));
    if (auto at = def.find(" ON ONLY "); at != std::string::npos) def.erase(at + 3, 5);
    NAVMARK_RETURN_IF_ERROR(conn.Execute("DROP INDEX \"" + name + "\""));
    out.push_back({"index " + name, std::move(def)});
  }
  // Nothing references the key since migration 0008 dropped landmark_stats' foreign key; a
  // schema before it keeps the key (and maintains it row by row).
  NAVMARK_ASSIGN_OR_RETURN(
      auto pk, conn.Query("SELECT conname, pg_get_constraintdef(oid) FROM pg_constraint "
                          "WHERE conrelid = 'landmarks'::regclass AND contype = 'p' AND "
                          "NOT EXISTS (SELECT 1 FROM pg_constraint f "
                          "WHERE f.confrelid = 'landmarks'::regclass)"));
  for (int i = 0; i < pk.rows(); ++i) {
    const std::string name = "\"" + std::string(pk.Text(i, 0)) + "\"";
    NAVMARK_RETURN_IF_ERROR(conn.Execute("ALTER TABLE landmarks DROP CONSTRAINT " + name));
    out.push_back(
        {"primary key " + std::string(pk.Text(i, 0)),
         "ALTER TABLE landmarks ADD CONSTRAINT " + name + " " + std::string(pk.Text(i, 1))});
  }
  return out;
}
}  // namespace

LandmarkWriter::LandmarkWriter(Connection& conn, int source_id, common::DescriptorKind kind,
                               const WriterOptions& options)
    : conn_(&conn),
      source_id_(source_id),
      kind_(kind),
      options_(options),
      copy_(std::make_unique<CopyBinaryWriter>(conn)) {}

StatusOr<LandmarkWriter> LandmarkWriter::Begin(Connection& conn, int source_id,
                                               common::DescriptorKind kind,
                                               const WriterOptions& options) {
  NAVMARK_RETURN_IF_ERROR(options.thresholds.Validate());
  // Temporary tables are not WAL-logged: staging costs little more than the COPY itself.
  NAVMARK_RETURN_IF_ERROR(conn.Execute(
      "CREATE TEMP TABLE landmark_staging (lon float8, lat float8, h float8, sigma_h real, "
      "sigma_v real, tile int8, scale real, orient real, response real, descriptor bytea) "
      "ON COMMIT DROP"));
  LandmarkWriter w(conn, source_id, kind, options);
  NAVMARK_RETURN_IF_ERROR(w.copy_->Begin("COPY landmark_staging FROM STDIN (FORMAT binary)"));
  return w;
}

void LandmarkWriter::Stage(const Held& h, const uint8_t* descriptor) {
  CopyBinaryWriter& c = *copy_;
  c.StartRow(10);
  c.Float8(h.lon_deg);
  c.Float8(h.lat_deg);
  c.Float8(h.height_m);
  c.Float4(h.sigma_h_m);
  c.Float4(h.sigma_v_m);
  c.Int8(h.base_tile);
  c.Float4(h.abs_scale_m);
  // Float rounding must not turn 359.99999 into 360, which the schema refuses.
  c.Float4(std::min(h.orientation_deg, std::nextafter(360.0f, 0.0f)));
  c.Float4(h.response);
  c.Bytes(descriptor, common::Info(kind_).bytes);
}

void LandmarkWriter::Add(const StagedLandmark& l) {
  const Held h{l.lon_deg,   l.lat_deg,     l.height_m,        l.sigma_h_m, l.sigma_v_m,
               l.base_tile, l.abs_scale_m, l.orientation_deg, l.response};
  max_response_ = std::max(max_response_, static_cast<double>(l.response));
  ++added_;
  // Without a sort buffer, each landmark is staged as it comes.
  if (options_.sort_buffer_bytes == 0) return Stage(h, l.descriptor);
  const size_t bytes = common::Info(kind_).bytes;
  if (per_block_ == 0) per_block_ = std::max<size_t>(1, (size_t{1} << 20) / bytes);
  if (held_.size() % per_block_ == 0) {
    descriptor_blocks_.push_back(std::make_unique_for_overwrite<uint8_t[]>(per_block_ * bytes));
  }
  std::memcpy(descriptor_blocks_.back().get() + (held_.size() % per_block_) * bytes, l.descriptor,
              bytes);
  held_.push_back(h);
}

const uint8_t* LandmarkWriter::HeldDescriptor(size_t i) const {
  return descriptor_blocks_[i / per_block_].get() + (i % per_block_) * common::Info(kind_).bytes;
}

size_t LandmarkWriter::HeldBytes() const {
  return held_.size() * (sizeof(Held) + common::Info(kind_).bytes);
}

StatusOr<int64_t> LandmarkWriter::SendHeld(bool cap) {
  // The order of the insert below, and of the density cap's ranking: ties in response go to
  // the lower position, so the same source and settings always store the same landmarks.
  // 16-byte keys are sorted, not the landmarks (64 bytes, and their descriptors elsewhere).
  const common::Stopwatch t;
  struct Key {
    int64_t tile;
    uint32_t rank;  // DescendingOrder(response)
    uint32_t at;    // index in held_
  };
  std::vector<Key> keys(held_.size());
  for (size_t i = 0; i < held_.size(); ++i) {
    keys[i] = {held_[i].base_tile, DescendingOrder(held_[i].response), static_cast<uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end(), [this](const Key& a, const Key& b) {
    if (a.tile != b.tile) return a.tile < b.tile;
    if (a.rank != b.rank) return a.rank < b.rank;
    const Held &x = held_[a.at], &y = held_[b.at];
    if (PgLess(x.lon_deg, y.lon_deg) || PgLess(y.lon_deg, x.lon_deg)) {
      return PgLess(x.lon_deg, y.lon_deg);
    }
    return PgLess(x.lat_deg, y.lat_deg);
  });
  sort_seconds_ += t.Seconds();
  int64_t sent = 0, in_tile = 0;
  for (size_t i = 0; i < keys.size(); ++i) {
    in_tile = i > 0 && keys[i].tile == keys[i - 1].tile ? in_tile + 1 : 0;
    if (cap && options_.max_per_tile > 0 && in_tile >= options_.max_per_tile) continue;
    Stage(held_[keys[i].at], HeldDescriptor(keys[i].at));
    ++sent;
    if (sent % 4096 == 0) NAVMARK_RETURN_IF_ERROR(copy_->MaybeFlush());
  }
  std::deque<Held>().swap(held_);
  descriptor_blocks_.clear();
  return sent;
}

Status LandmarkWriter::MaybeFlush() {
  // (A key's index is 32 bits, which no buffer of a sane size reaches.)
  if (options_.sort_buffer_bytes > 0 &&
      (HeldBytes() >= options_.sort_buffer_bytes || held_.size() >= UINT32_MAX)) {
    // Too large to sort here whole: this run is staged sorted and the server sorts them all.
    NAVMARK_RETURN_IF_ERROR(SendHeld(/*cap=*/false).status());
    ++runs_sent_;
  }
  return copy_->MaybeFlush();
}

StatusOr<WriteReport> LandmarkWriter::Finish() {
  WriteReport rep;
  // Sorted (and capped) here when the whole source was held; else the server sorts and caps.
  const bool server_sorts = options_.sort_buffer_bytes == 0 || runs_sent_ > 0;
  NAVMARK_RETURN_IF_ERROR(SendHeld(/*cap=*/!server_sorts).status());
  NAVMARK_RETURN_IF_ERROR(copy_->Finish());
  const int64_t staged = added_, sent = copy_->rows();
  rep.copy_seconds = copy_->io_seconds();
  rep.sort_seconds = sort_seconds_;
  const common::Stopwatch t;
  // r_max of eq. 80 is per descriptor kind over the whole store. If this source raises it,
  // re-rank the never-classified landmarks of earlier sources so that all share one scale.
  const std::string kind_id = std::to_string(static_cast<int>(kind_));
  NAVMARK_ASSIGN_OR_RETURN(auto old_max, conn_->Query("SELECT max_response FROM descriptor_kinds "
                                                      "WHERE id = $1 FOR UPDATE",
                                                      {kind_id}));
  const float old_r_max = static_cast<float>(old_max.Double(0, 0));
  const float new_r_max = std::max(old_r_max, static_cast<float>(max_response_));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", new_r_max);
  NAVMARK_RETURN_IF_ERROR(
      conn_->Query("UPDATE descriptor_kinds SET max_response = $2 WHERE id = $1", {kind_id, buf})
          .status());
  // A constant (the same float as the column holds), so the planner inlines navmark_navrank:
  // a subquery argument would run it per row, 27 % slower on 1M landmarks.
  const std::string r_max_sql = "'" + std::string(buf) + "'::real::float8";
  if (new_r_max > old_r_max && old_r_max > 0) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto up, conn_->Query("UPDATE landmarks l SET navrank = " +
                                  NavRankSql(options_.thresholds, r_max_sql) +
                                  " WHERE descriptor_kind = $1 AND source_id <> $2 AND NOT EXISTS ("
                                  "SELECT 1 FROM landmark_stats s WHERE s.landmark_id = l.id AND "
                                  "(s.inliers > 0 OR s.outliers > 0))",
                              {kind_id, std::to_string(source_id_)}));
    rep.rescaled = up.affected_rows();
  }
  // First load of a large source into an empty table: build the indexes, and the primary key,
  // after the insert; a sorted build is cheaper than a million row-by-row inserts into each.
  std::vector<Rebuild> rebuild;
  if (staged >= options_.rebuild_indexes_from) {
    NAVMARK_ASSIGN_OR_RETURN(auto empty,
                             conn_->Query("SELECT NOT EXISTS (SELECT 1 FROM landmarks)"));
    if (empty.Text(0, 0) == "t") {
      NAVMARK_ASSIGN_OR_RETURN(rebuild, DropIndexesAndKey(*conn_));
      rep.rebuilt_indexes = true;
    }
  }
  // Sorted by tile and rank, so each tile's best landmarks sit together on few heap pages. The
  // writer staged them in that order when it held the whole source, and a temporary table's
  // sequential scan returns its rows in the order they were written (no synchronised scans of
  // local buffers, no parallel workers), so the server need not sort them again; if it ever
  // did not, only the heap's locality would suffer, not the answers.
  // The density cap keeps each base tile's strongest; ties in response go to the lower
  // position, so the same source and settings always store the same landmarks.
  std::string from = "landmark_staging", order;
  if (server_sorts) {
    order = " ORDER BY tile, response DESC";
    if (options_.max_per_tile > 0) {
      from =
          "(SELECT *, row_number() OVER (PARTITION BY tile ORDER BY response DESC, lon, lat) "
          "AS tile_rank FROM landmark_staging) s WHERE tile_rank <= " +
          std::to_string(options_.max_per_tile);
    }
  }
  const common::Stopwatch t_insert;
  NAVMARK_ASSIGN_OR_RETURN(
      auto moved,
      conn_->Query("INSERT INTO landmarks (source_id, descriptor_kind, position, sigma_h_m, "
                   "sigma_v_m, base_tile, abs_scale_m, orientation_deg, response, navrank, "
                   "descriptor) SELECT $2, $1, ST_SetSRID(ST_MakePoint(lon, lat, h), 4326), "
                   "sigma_h, sigma_v, tile, scale, orient, response, " +
                       NavRankSql(options_.thresholds, r_max_sql) + ", descriptor FROM " + from +
                       order,
                   {kind_id, std::to_string(source_id_)}));
  rep.insert_seconds = t_insert.Seconds();
  rep.landmarks = moved.affected_rows();
  rep.dropped_by_cap = staged - rep.landmarks;
  if (rep.landmarks > sent || (!server_sorts && rep.landmarks != sent) ||
      (options_.max_per_tile == 0 && rep.dropped_by_cap != 0)) {
    return common::Internal("staged " + std::to_string(sent) + " landmarks but stored " +
                            std::to_string(rep.landmarks));
  }
  NAVMARK_RETURN_IF_ERROR(conn_->Execute("DROP TABLE landmark_staging"));
  const common::Stopwatch t_index;
  for (const Rebuild& r : rebuild) {
    NAVMARK_RETURN_IF_ERROR(conn_->Execute(r.sql).WithContext("rebuilding " + r.what));
  }
  rep.index_seconds = t_index.Seconds();
  rep.max_response = new_r_max;
  rep.finish_seconds = t.Seconds();
  return rep;
}

}  // namespace navmark::server::store
