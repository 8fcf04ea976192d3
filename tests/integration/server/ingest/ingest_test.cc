#include "server/ingest/ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <thread>

#include "common/navrank.h"
#include "common/tiles.h"
#include "geodata/geoid.h"
#include "server/store/landmark_store.h"
#include "support/postgis_env.h"
#include "support/raster_fixtures.h"

namespace navmark::server::ingest {
namespace {
using testing::GeoTiffSpec;
using testing::ScratchDatabase;

constexpr double kE0 = 600000, kN0 = 5250000, kGsd = 2.0;
constexpr int kW = 1200, kH = 900;

// A DEM (in geographic coordinates, unlike the UTM image) whose heights are a plane.
double DemPlane(double lon, double lat) { return 450 + 2000 * (lon + 97.7) - 1500 * (lat - 47.4); }

class IngestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    texture_ = testing::MakeTexture(kW, kH, 17);
    GeoTiffSpec s;
    s.geotransform = {kE0, kGsd, 0, kN0, 0, -kGsd};
    image_ = dir_.Path("ortho.tif");
    ASSERT_TRUE(testing::WriteGeoTiff(image_, texture_, s));
    // DEM covering the image with margin: EPSG:4326, 0.0005 degree posts.
    cv::Mat z(200, 200, CV_32F);
    for (int r = 0; r < z.rows; ++r) {
      for (int c = 0; c < z.cols; ++c) {
        z.at<float>(r, c) =
            static_cast<float>(DemPlane(-97.7 + (c + 0.5) * 0.0005, 47.44 - (r + 0.5) * 0.0005));
      }
    }
    GeoTiffSpec d;
    d.srs = "EPSG:4326";
    d.geotransform = {-97.7, 0.0005, 0, 47.44, 0, -0.0005};
    dem_ = dir_.Path("dem.tif");
    ASSERT_TRUE(testing::WriteGeoTiff(dem_, z, d));
  }

  IngestOptions Options() const {
    IngestOptions o;
    o.raster = image_;
    o.dem = dem_;
    o.block_size = 512;
    o.overlap = 64;
    return o;
  }

  void ExpectEmpty(ScratchDatabase& db) {
    EXPECT_EQ(db.Scalar("SELECT count(*) FROM reference_sources"), "0");
    EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), "0");
  }

  testing::TempDir dir_;
  cv::Mat texture_;
  std::string image_, dem_;
};

TEST_F(IngestTest, StoresLandmarksWithPositionHeightTileAndNavRank) {
  ScratchDatabase db;
  auto rep = Ingest(db.conn(), Options());
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->already_present);
  EXPECT_GT(rep->landmarks, 1000);
  EXPECT_EQ(rep->blocks, 3 * 2);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), std::to_string(rep->landmarks));
  EXPECT_EQ(db.Scalar("SELECT landmark_count FROM reference_sources"),
            std::to_string(rep->landmarks));

  auto geoid = geodata::GeoidGrid::Load();
  ASSERT_TRUE(geoid.ok());
  auto r = db.conn().Query(
      "SELECT ST_X(position), ST_Y(position), ST_Z(position), base_tile, navrank, response, "
      "abs_scale_m, sigma_h_m, sigma_v_m, (SELECT max_response FROM descriptor_kinds WHERE id = "
      "1), "
      "ST_Contains(s.footprint, position) FROM landmarks, reference_sources s");
  ASSERT_TRUE(r.ok());
  const double r_max = r->Double(0, 9);
  EXPECT_GT(r_max, 0);
  int top = 0;
  for (int i = 0; i < r->rows(); ++i) {
    const double lon = r->Double(i, 0), lat = r->Double(i, 1), h = r->Double(i, 2);
    EXPECT_EQ(r->Text(i, 10), "t") << "landmark outside the image footprint";
    // eq. 74: ellipsoidal height = DEM (MSL) + undulation.
    EXPECT_NEAR(h - geoid->Undulation(lat, lon), DemPlane(lon, lat), 0.01);
    const auto tile = common::TileForLonLat(lon, lat, 15);
    ASSERT_TRUE(tile.ok());
    EXPECT_EQ(r->Int(i, 3), static_cast<int64_t>(common::PackTileId(*tile)));
    const float response = static_cast<float>(r->Double(i, 5));
    EXPECT_EQ(r->Int(i, 4), common::NavRankFromResponse(response, static_cast<float>(r_max), {}));
    top += r->Int(i, 4) == 127;
    // Absolute scale = keypoint size x GSD: BRISK sizes are at least ~9 px.
    EXPECT_GT(r->Double(i, 6), 5 * kGsd);
    EXPECT_NEAR(r->Double(i, 7), 0.5 * kGsd, 0.01);
    EXPECT_DOUBLE_EQ(r->Double(i, 8), 5.0);
  }
  EXPECT_GE(top, 1);  // the strongest keypoint gets tau_r2
}

TEST_F(IngestTest, TileQueriesReturnWhatWasIngested) {
  ScratchDatabase db;
  auto rep = Ingest(db.conn(), Options());
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  auto store = store::LandmarkStore::Open(db.conn());
  ASSERT_TRUE(store.ok());
  // The base tile holding the most landmarks.
  auto busiest = db.conn().Query(
      "SELECT base_tile, count(*) FROM landmarks GROUP BY 1 ORDER BY 2 DESC, 1 LIMIT 1");
  ASSERT_TRUE(busiest.ok());
  const auto tile = common::UnpackTileId(static_cast<uint64_t>(busiest->Int(0, 0)));
  ASSERT_TRUE(tile.ok());
  store::LandmarkFilter f;
  f.limit = 50;
  f.min_scale_m = 30;
  f.max_scale_m = 80;
  auto got = store->BestInTile(*tile, f);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  auto want = db.conn().Query(
      "SELECT id FROM landmarks WHERE base_tile = " + std::to_string(busiest->Int(0, 0)) +
      " AND abs_scale_m BETWEEN 30 AND 80 ORDER BY navrank DESC, id LIMIT 50");
  ASSERT_TRUE(want.ok());
  ASSERT_GT(want->rows(), 10);
  ASSERT_EQ(static_cast<int>(got->size()), want->rows());
  for (int i = 0; i < want->rows(); ++i) {
    EXPECT_EQ(got->id[i], want->Int(i, 0));
    EXPECT_GE(got->abs_scale_m[i], 30);
    EXPECT_LE(got->abs_scale_m[i], 80);
    if (i > 0) {
      EXPECT_GE(got->navrank[i - 1], got->navrank[i]);
    }
    EXPECT_EQ(*common::TileForLonLat(got->lon_deg[i], got->lat_deg[i], 15), *tile);
  }
}

TEST_F(IngestTest, ReIngestingTheSameSourceAddsNothing) {
  ScratchDatabase db;
  auto first = Ingest(db.conn(), Options());
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  auto again = Ingest(db.conn(), Options());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(again->already_present);
  EXPECT_EQ(again->source_id, first->source_id);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), std::to_string(first->landmarks));
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM reference_sources"), "1");
  // A float raster (stretched to 8 bits from its statistics) is recognised too, and its
  // folder is left as it was: no .aux.xml statistics file beside it.
  cv::Mat f32;
  texture_.convertTo(f32, CV_32F, 12.5, -300.0);
  GeoTiffSpec fs_spec;
  fs_spec.geotransform = {kE0, kGsd, 0, kN0, 0, -kGsd};
  testing::TempDir float_dir;
  const std::string float_path = float_dir.Path("reflectance.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(float_path, f32, fs_spec));
  IngestOptions fo = Options();
  fo.raster = float_path;
  auto f1 = Ingest(db.conn(), fo);
  ASSERT_TRUE(f1.ok()) << f1.status().ToString();
  auto f2 = Ingest(db.conn(), fo);
  ASSERT_TRUE(f2.ok()) << f2.status().ToString();
  EXPECT_TRUE(f2->already_present);
  EXPECT_FALSE(std::filesystem::exists(float_path + ".aux.xml"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(float_dir.path()),
                          std::filesystem::directory_iterator()),
            1);
  // Other settings are another source.
  IngestOptions orb = Options();
  orb.kind = common::DescriptorKind::kOrb;
  auto other = Ingest(db.conn(), orb);
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  EXPECT_FALSE(other->already_present);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM reference_sources"), "3");
  EXPECT_EQ(db.Scalar("SELECT count(DISTINCT descriptor_kind) FROM landmarks"), "2");
}

TEST_F(IngestTest, ConcurrentIngestsOfOneSourceWriteItOnce) {
  ScratchDatabase db;
  auto other = store::Connection::Open(db.conninfo());
  ASSERT_TRUE(other.ok());
  const IngestOptions o = Options();
  std::optional<common::StatusOr<IngestReport>> a, b;
  std::thread ta([&] { a.emplace(Ingest(db.conn(), o)); });
  std::thread tb([&] { b.emplace(Ingest(*other, o)); });
  ta.join();
  tb.join();
  ASSERT_TRUE(a->ok()) << a->status().ToString();
  ASSERT_TRUE(b->ok()) << b->status().ToString();
  EXPECT_NE((*a)->already_present, (*b)->already_present) << "exactly one writes the source";
  EXPECT_EQ((*a)->source_id, (*b)->source_id);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM reference_sources"), "1");
  const int64_t n = (*a)->already_present ? (*b)->landmarks : (*a)->landmarks;
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), std::to_string(n));
}

TEST_F(IngestTest, OverlappingBlocksStoreEachKeypointOnce) {
  ScratchDatabase small_blocks, one_block;
  IngestOptions o = Options();
  o.block_size = 256;
  auto a = Ingest(small_blocks.conn(), o);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->blocks, 5 * 4);
  // A keypoint detected by two blocks would appear twice with the same place, scale and
  // angle; so would a keypoint the detector reports twice, which ingest also drops. (One
  // place at several scales is legitimate: those differ in size.)
  const std::string twins =
      "SELECT count(*) FROM landmarks a JOIN landmarks b ON a.id < b.id "
      "AND ST_DWithin(a.position::geography, b.position::geography, 0.2) "
      "AND abs(a.abs_scale_m - b.abs_scale_m) < 0.01 AND abs(a.orientation_deg - "
      "b.orientation_deg) < 0.5";
  EXPECT_EQ(small_blocks.Scalar(twins), "0");
  o.block_size = 2048;
  auto b = Ingest(one_block.conn(), o);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->blocks, 1);
  // Blocked detection finds what whole-image detection finds, within a few per cent.
  EXPECT_NEAR(static_cast<double>(a->landmarks) / b->landmarks, 1.0, 0.05);
}

TEST_F(IngestTest, OrientationIsTrueNorthWhateverTheImageRotation) {
  // The same ground, once north-up and once stored rotated 90 degrees with a rotated
  // geotransform. Landmarks at the same place must point the same way on the ground.
  cv::Mat rotated;
  cv::rotate(texture_, rotated, cv::ROTATE_90_CLOCKWISE);
  GeoTiffSpec s;
  // B(col, row) = A(x = row, y = H - col): E = E0 + g row, N = N0 - g H + g col.
  s.geotransform = {kE0, 0, kGsd, kN0 - kGsd * kH, kGsd, 0};
  const std::string rot_path = dir_.Path("rotated.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(rot_path, rotated, s));
  ScratchDatabase db;
  IngestOptions a = Options();
  a.block_size = 2048;
  IngestOptions b = a;
  b.raster = rot_path;
  ASSERT_TRUE(Ingest(db.conn(), a).ok());
  auto rb = Ingest(db.conn(), b);
  ASSERT_TRUE(rb.ok()) << rb.status().ToString();
  // The box of 1e-5 degrees (at least 0.75 m here, at 47 degrees N) holds the 0.5 m circle and
  // lets the GiST index find the candidates: the geography distance alone scanned every
  // landmark of source 2 for each of source 1 (38 s of the suite).
  auto pairs = db.conn().Query(
      "SELECT a.orientation_deg, b.orientation_deg FROM landmarks a JOIN LATERAL ("
      " SELECT orientation_deg FROM landmarks b WHERE b.source_id = 2 AND "
      " b.position && ST_Expand(a.position, 1e-5) AND "
      " ST_DWithin(a.position::geography, b.position::geography, 0.5) LIMIT 1) b ON true "
      "WHERE a.source_id = 1");
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  ASSERT_GT(pairs->rows(), 500);
  std::vector<double> diffs;
  for (int i = 0; i < pairs->rows(); ++i) {
    double d = std::fmod(std::abs(pairs->Double(i, 0) - pairs->Double(i, 1)), 360.0);
    diffs.push_back(std::min(d, 360 - d));
  }
  std::sort(diffs.begin(), diffs.end());
  EXPECT_LT(diffs[diffs.size() / 2], 3.0) << "median orientation disagreement (degrees)";
  // Had the rotation been ignored, they would disagree by 90 degrees.
}

TEST_F(IngestTest, NavRankSharesOneScaleAcrossSources) {
  ScratchDatabase db;
  // A faint copy first (low responses), then the full-contrast image raises r_max.
  cv::Mat faint = texture_ * 0.3 + 90;
  GeoTiffSpec s;
  s.geotransform = {kE0 + 5000, kGsd, 0, kN0, 0, -kGsd};
  const std::string faint_path = dir_.Path("faint.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(faint_path, faint, s));
  IngestOptions o = Options();
  o.raster = faint_path;
  o.dem.clear();
  o.terrain_height_m = 400;
  auto first = Ingest(db.conn(), o);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  auto second = Ingest(db.conn(), Options());
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_GT(second->max_response, first->max_response);
  EXPECT_EQ(second->rescaled, first->landmarks);
  auto r = db.conn().Query("SELECT response, navrank FROM landmarks");
  ASSERT_TRUE(r.ok());
  for (int i = 0; i < r->rows(); ++i) {
    EXPECT_EQ(r->Int(i, 1),
              common::NavRankFromResponse(static_cast<float>(r->Double(i, 0)),
                                          static_cast<float>(second->max_response), {}));
  }
}

TEST_F(IngestTest, FirstLargeLoadRebuildsTheSameIndexes) {
  ScratchDatabase db;
  const std::string defs =
      "SELECT string_agg(indexdef, E'\\n' ORDER BY indexname) FROM pg_indexes "
      "WHERE tablename = 'landmarks'";
  const std::string before = db.Scalar(defs);
  ASSERT_NE(before.find("landmarks_position_idx"), std::string::npos);
  IngestOptions o = Options();
  o.rebuild_indexes_from = 1;  // take the first-load path with a small image
  auto first = Ingest(db.conn(), o);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_TRUE(first->rebuilt_indexes);
  EXPECT_EQ(db.Scalar(defs), before);
  EXPECT_EQ(
      db.Scalar("SELECT bool_and(indisvalid) FROM pg_index WHERE indrelid = 'landmarks'::regclass"),
      "t");
  // Rebuilt on every partition too: 4 indexes (the key and three) on each of 17.
  EXPECT_EQ(db.Scalar("SELECT count(*) FILTER (WHERE indisvalid) || '/' || count(*) FROM pg_index "
                      "WHERE indrelid IN (SELECT relid FROM pg_partition_tree('landmarks') "
                      "WHERE isleaf)"),
            "68/68");
  // The store is no longer empty: the next source maintains the indexes row by row.
  o.kind = common::DescriptorKind::kOrb;
  auto second = Ingest(db.conn(), o);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_FALSE(second->rebuilt_indexes);
  // And queries find what was written through the rebuilt indexes.
  ASSERT_TRUE(db.conn().Execute("SET enable_seqscan = off").ok());
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks WHERE position && "
                      "ST_MakeEnvelope(-180, -90, 180, 90, 4326)"),
            std::to_string(first->landmarks + second->landmarks));
}

TEST_F(IngestTest, InterruptedIngestLeavesNothing) {
  ScratchDatabase db;
  IngestOptions o = Options();
  o.after_block = [](int done) {
    return done == 3 ? common::Cancelled("stopped by the test after 3 blocks") : common::OkStatus();
  };
  auto r = Ingest(db.conn(), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), common::StatusCode::kCancelled);
  ExpectEmpty(db);
  // And the same source ingests cleanly afterwards.
  auto again = Ingest(db.conn(), Options());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(again->already_present);
}

// Density control: a lower detector threshold finds more landmarks, and a cap per base tile
// keeps exactly the strongest of each tile, so a busy tile is cut and a sparse one keeps all.
TEST_F(IngestTest, DensityIsSetByThresholdAndCappedPerTileKeepingTheStrongest) {
  ScratchDatabase db;
  IngestOptions all = Options();
  all.detector_threshold = 20;
  all.max_per_tile = 0;
  auto full = Ingest(db.conn(), all);
  ASSERT_TRUE(full.ok()) << full.status().ToString();
  IngestOptions opencv = Options();  // as before density control: OpenCV's 30, no cap
  opencv.detector_threshold = 30;
  opencv.max_per_tile = 0;
  auto plain = Ingest(db.conn(), opencv);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_FALSE(plain->already_present);
  EXPECT_GT(full->landmarks, plain->landmarks * 5 / 4);
  const std::string per_tile = "SELECT base_tile, count(*) AS n FROM landmarks WHERE source_id = " +
                               std::to_string(full->source_id) + " GROUP BY base_tile";
  const int max_n = std::stoi(db.Scalar("SELECT max(n) FROM (" + per_tile + ") t"));
  const int min_n = std::stoi(db.Scalar("SELECT min(n) FROM (" + per_tile + ") t"));
  ASSERT_GT(max_n, min_n) << "the fixture needs tiles of different counts";
  const int cap = (max_n + min_n) / 2;

  IngestOptions capped_options = all;
  capped_options.max_per_tile = cap;
  auto capped = Ingest(db.conn(), capped_options);
  ASSERT_TRUE(capped.ok()) << capped.status().ToString();
  EXPECT_FALSE(capped->already_present);
  const std::string src = std::to_string(capped->source_id);
  const std::string full_src = std::to_string(full->source_id);
  // Each tile keeps min(its count, cap): what the uncapped source has, cut at the cap.
  const std::string expected =
      db.Scalar("SELECT sum(least(n, " + std::to_string(cap) + ")) FROM (" + per_tile + ") t");
  EXPECT_EQ(std::to_string(capped->landmarks), expected);
  EXPECT_EQ(capped->dropped_by_cap, full->landmarks - capped->landmarks);
  EXPECT_GT(capped->dropped_by_cap, 0);
  EXPECT_EQ(db.Scalar("SELECT max(n) FROM (SELECT count(*) AS n FROM landmarks WHERE source_id = " +
                      src + " GROUP BY base_tile) t"),
            std::to_string(cap));
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM reference_sources WHERE id = " + src +
                      " AND landmark_count = " + std::to_string(capped->landmarks)),
            "1");
  // No landmark left out of a tile is stronger than one kept there.
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks f WHERE f.source_id = " + full_src +
                      " AND NOT EXISTS (SELECT 1 FROM landmarks c WHERE c.source_id = " + src +
                      " AND c.position = f.position AND c.descriptor = f.descriptor) AND "
                      "f.response > (SELECT min(c.response) FROM landmarks c WHERE c.source_id = " +
                      src + " AND c.base_tile = f.base_tile)"),
            "0");
  // The same cap again is the same source.
  auto again = Ingest(db.conn(), capped_options);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->already_present);
  EXPECT_EQ(again->source_id, capped->source_id);
  // BRISK's defaults are threshold 10 and a cap of 600: the same source as asking for them.
  auto by_default = Ingest(db.conn(), Options());
  ASSERT_TRUE(by_default.ok()) << by_default.status().ToString();
  IngestOptions spelled = Options();
  spelled.detector_threshold = 10;
  spelled.max_per_tile = 600;
  auto same = Ingest(db.conn(), spelled);
  ASSERT_TRUE(same.ok());
  EXPECT_TRUE(same->already_present);
  EXPECT_EQ(same->source_id, by_default->source_id);
  EXPECT_GT(by_default->landmarks, full->landmarks);
}

TEST_F(IngestTest, BadInputIsRefusedAndWritesNothing) {
  ScratchDatabase db;
  struct Case {
    std::string name;
    IngestOptions options;
    std::string expect;
  };
  std::vector<Case> cases;

  IngestOptions missing = Options();
  missing.raster = dir_.Path("nope.tif");
  cases.push_back({"missing file", missing, "does not exist"});

  GeoTiffSpec plain;
  plain.with_geotransform = false;
  plain.srs = "";
  IngestOptions nogeo = Options();
  nogeo.raster = dir_.Path("plain.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(nogeo.raster, texture_, plain));
  cases.push_back({"no georeference", nogeo, "no georeference"});

  GeoTiffSpec local;
  local.geotransform = {0, 1, 0, 0, 0, -1};
  local.srs = R"(LOCAL_CS["lab",UNIT["metre",1],AXIS["X",EAST],AXIS["Y",NORTH]])";
  IngestOptions unknown = Options();
  unknown.raster = dir_.Path("local.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(unknown.raster, texture_, local));
  cases.push_back({"unknown CRS", unknown, "WGS-84"});

  cv::Mat small_dem(10, 10, CV_32F, cv::Scalar(100));
  GeoTiffSpec far;
  far.srs = "EPSG:4326";
  far.geotransform = {10, 0.001, 0, 10, 0, -0.001};
  IngestOptions uncovered = Options();
  uncovered.dem = dir_.Path("far_dem.tif");
  ASSERT_TRUE(testing::WriteGeoTiff(uncovered.dem, small_dem, far));
  cases.push_back({"DEM not covering", uncovered, "does not cover"});

  // Truncated: a valid GeoTIFF cut to 40 % of its bytes (uncompressed, so GDAL still opens it).
  const std::string cut = dir_.Path("truncated.tif");
  std::filesystem::copy_file(image_, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) * 4 / 10);
  IngestOptions truncated = Options();
  truncated.raster = cut;
  cases.push_back({"truncated file", truncated, "truncated or corrupt"});

  const std::string junk = dir_.Path("junk.tif");
  {
    FILE* f = std::fopen(junk.c_str(), "wb");
    for (int i = 0; i < 5000; ++i) std::fputc((i * 7919) & 0xff, f);
    std::fclose(f);
  }
  IngestOptions corrupt = Options();
  corrupt.raster = junk;
  cases.push_back({"corrupt file", corrupt, "cannot open"});

  IngestOptions band = Options();
  band.band = 3;
  cases.push_back({"unreadable band", band, "band 3 does not exist"});

  GeoTiffSpec flat_spec;
  flat_spec.geotransform = {kE0, kGsd, 0, kN0, 0, -kGsd};
  IngestOptions blank = Options();
  blank.raster = dir_.Path("blank.tif");
  ASSERT_TRUE(
      testing::WriteGeoTiff(blank.raster, cv::Mat(600, 600, CV_8U, cv::Scalar(90)), flat_spec));
  cases.push_back({"blank image", blank, "no keypoints"});

  IngestOptions block = Options();
  block.block_size = 10;
  cases.push_back({"tiny block", block, "block size"});

  IngestOptions date = Options();
  date.acquisition_date = "2012/07/31";
  cases.push_back({"bad date", date, "YYYY-MM-DD"});

  IngestOptions fast = Options();
  fast.detector_threshold = 2.5;
  cases.push_back({"fractional FAST threshold", fast, "whole number of grey levels 1-255"});

  IngestOptions contrast = Options();
  contrast.kind = common::DescriptorKind::kSift;
  contrast.detector_threshold = 4;
  cases.push_back({"SIFT threshold above 1", contrast, "between 0 and 1"});

  IngestOptions cap = Options();
  cap.max_per_tile = -5;
  cases.push_back({"negative cap", cap, "--max-per-tile -5"});

  for (const auto& c : cases) {
    auto r = Ingest(db.conn(), c.options);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
        << c.name << ": " << r.status().message();
    ExpectEmpty(db);
  }
}

}  // namespace
}  // namespace navmark::server::ingest
