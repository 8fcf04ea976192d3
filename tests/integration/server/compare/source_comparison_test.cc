#include "server/compare/source_comparison.h"

#include <gtest/gtest.h>

#include "server/ingest/ingest.h"
#include "server/store/source_offsets.h"
#include "support/postgis_env.h"
#include "support/raster_fixtures.h"

namespace navmark::server::compare {
namespace {
using testing::ScratchDatabase;

constexpr double kE0 = 600000, kN0 = 5250000, kGsd = 4.0;

class SourceComparisonTest : public ::testing::Test {
 protected:
  // An orthoimage of texture at 4 m (UTM 14N), its top-left corner at (east, north).
  std::string Image(const std::string& name, double east, double north, uint64_t seed) {
    testing::GeoTiffSpec s;
    s.geotransform = {east, kGsd, 0, north, 0, -kGsd};
    const std::string path = dir_.Path(name);
    EXPECT_TRUE(testing::WriteGeoTiff(path, testing::MakeTexture(600, 500, seed), s));
    return path;
  }
  // Ingests it: templates unless `kind` says otherwise, registered `offset_ne` (m) off.
  int Ingest(ScratchDatabase& db, const std::string& raster, Eigen::Vector2d offset_ne = {0, 0},
             common::DescriptorKind kind = common::DescriptorKind::kTemplate) {
    ingest::IngestOptions o;
    o.raster = raster;
    o.terrain_height_m = 300;
    o.kind = kind;
    o.offset_ned = Eigen::Vector3d(offset_ne.x(), offset_ne.y(), 0);
    auto r = ingest::Ingest(db.conn(), o);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? r->source_id : 0;
  }
  testing::TempDir dir_;
};

TEST_F(SourceComparisonTest, MeasuresAndStoresTheOffsetBetweenOverlappingTemplateSources) {
  ScratchDatabase db;
  const std::string image = Image("a.tif", kE0, kN0, 11);
  const int a = Ingest(db, image);
  const int b = Ingest(db, image, {2.6, -1.4});  // the same ground registered elsewhere
  Ingest(db, image, {0, 0}, common::DescriptorKind::kBrisk);  // keypoints: not compared
  // Templates of other ground, 50 km away: no overlap.
  Ingest(db, Image("far.tif", kE0 + 50000, kN0, 12));
  int calls = 0;
  auto done = CompareSources(db.conn(), CompareOptions{},
                             [&](int i, int n, const store::OverlappingSources& p) {
                               EXPECT_EQ(i, calls++);
                               EXPECT_EQ(n, 1);
                               EXPECT_EQ(p.a, a);
                               EXPECT_EQ(p.b, b);
                               EXPECT_NEAR(p.overlap_km2, 600 * 500 * kGsd * kGsd / 1e6, 0.2);
                             });
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  ASSERT_EQ(done->size(), 1u);
  EXPECT_EQ(calls, 1);
  const store::SourceOffset& f = done->front().offset;
  EXPECT_TRUE(done->front().stored) << done->front().note;
  EXPECT_GT(f.matched, f.samples * 9 / 10);
  EXPECT_NEAR(f.offset_north_m, 2.6, 0.3);
  EXPECT_NEAR(f.offset_east_m, -1.4, 0.3);
  EXPECT_LT(std::max(f.spread_north_m, f.spread_east_m), 0.5);

  auto listed = store::ListSourceOffsets(db.conn());
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ(listed->front().source_a, a);
  EXPECT_EQ(listed->front().source_b, b);
  EXPECT_DOUBLE_EQ(listed->front().offset_north_m, f.offset_north_m);
  EXPECT_EQ(listed->front().matched, f.matched);
  EXPECT_FALSE(listed->front().measured_at.empty());

  // Measured again (fewer samples): the pair's row is replaced, not added to.
  CompareOptions fewer;
  fewer.samples = 100;
  ASSERT_TRUE(CompareSources(db.conn(), fewer).ok());
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM source_offsets"), "1");
  EXPECT_EQ(db.Scalar("SELECT samples FROM source_offsets"), "100");
  // Only the pairs with a source that overlaps nothing: none.
  CompareOptions only;
  only.only_source = b + 2;
  auto none = CompareSources(db.conn(), only);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST_F(SourceComparisonTest, UnlikeGroundIsReportedAndNotStored) {
  ScratchDatabase db;
  // Two textures over the same footprint: nothing in one is in the other.
  Ingest(db, Image("a.tif", kE0, kN0, 21));
  Ingest(db, Image("b.tif", kE0, kN0, 22));
  CompareOptions o;
  o.min_matched = 200;
  auto done = CompareSources(db.conn(), o);
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  ASSERT_EQ(done->size(), 1u);
  EXPECT_FALSE(done->front().stored);
  EXPECT_LT(done->front().offset.matched, 200);
  EXPECT_NE(done->front().note.find("not stored"), std::string::npos);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM source_offsets"), "0");
}

TEST_F(SourceComparisonTest, RefusesOptionsThatCannotMeasure) {
  ScratchDatabase db;
  CompareOptions o;
  o.offset.radius_m = 0;
  EXPECT_EQ(CompareSources(db.conn(), o).status().code(), common::StatusCode::kInvalidArgument);
  o = CompareOptions{};
  o.samples = 0;
  EXPECT_EQ(CompareSources(db.conn(), o).status().code(), common::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace navmark::server::compare
