// The wide-area search over templates on its own: over the crop world's templates (in another
// appearance: contrast inverted), a frame's correlation puts the peak in the cell under the
// image centre; a featureless frame (cloud) only moves the posterior; Restart and Observe put
// it where they are told, floors and all.
#include "client/search/template_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "client/cache/cached_landmarks.h"
#include "client/cache/tile_cache.h"
#include "features/template_patch.h"
#include "support/crop_world.h"

namespace navmark::client::search {
namespace {
using common::RadToDeg;
using testing::CropWorld;

struct Fixture {
  CropWorld world{91};
  std::unique_ptr<cache::TileCache> cache;
  std::unique_ptr<cache::CachedLandmarks> tiles;
  std::vector<const v1::LandmarkColumns*> columns;
};

Fixture* MakeFixture() {
  auto* f = new Fixture;
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_TRUE(
      features::ExtractTemplates(f->world.image(), cv::Mat(), CropWorld::kGsd, {}, &kps, &desc)
          .ok());
  f->world.FillCache(kps, desc, v1::DESCRIPTOR_KIND_TEMPLATE, std::vector<uint8_t>(kps.size(), 64));
  auto c = cache::TileCache::Open(f->world.cache_dir(), int64_t(1) << 32);
  EXPECT_TRUE(c.ok());
  f->cache = std::move(*c);
  f->tiles = std::make_unique<cache::CachedLandmarks>(f->cache.get(), f->world.query(), 4096);
  for (const auto& e : f->cache->List()) {
    auto t = f->tiles->Tile(e.tile);
    EXPECT_TRUE(t.ok());
    if (t.ok() && *t) f->columns.push_back(*t);
  }
  return f;
}

Fixture& TheFixture() {
  static const std::unique_ptr<Fixture> f(MakeFixture());
  return *f;
}

// The terrain the caller gives the search: the landmarks' mean height (as on board).
double MeanHeight(const std::vector<const v1::LandmarkColumns*>& columns) {
  double sum = 0;
  int64_t n = 0;
  for (const auto* t : columns)
    for (double h : t->height_m()) sum += h, ++n;
  return sum / double(n);
}

// The search over the world's middle, 2.4 km each way, at zoom 14 cells.
std::unique_ptr<TemplateSearch> MakeSearch() {
  Fixture& f = TheFixture();
  const common::Geodetic mid = f.world.Ground(1000, 1000);
  auto grid = SearchGrid::Around(RadToDeg(mid.lat), RadToDeg(mid.lon), 800, 800, 14);
  EXPECT_TRUE(grid.ok());
  auto s = TemplateSearch::Create(*grid, f.columns, f.world.camera(), MeanHeight(f.columns),
                                  CropWorld::kAgl);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(*s);
}

// The frame whose crop starts at world pixel (u0, v0), contrast inverted ("another year").
CropWorld::Frame Inverted(int u0, int v0, cv::RNG& rng) {
  const CropWorld& w = TheFixture().world;
  cv::Mat view = 255 - w.image()(cv::Rect(u0, v0, w.camera().width, w.camera().height));
  return w.Shot(u0, v0, view, {0, 0}, 800, rng);
}

common::StatusOr<TemplateSearchStep> StepAt(TemplateSearch& s, const CropWorld::Frame& fr,
                                            double dn = 0, double de = 0) {
  return s.Step(fr.grey, TheFixture().world.camera(), common::CameraMount::Downward(0), fr.truth,
                {0, 0, 0}, dn, de, 1, 1);
}

int CellUnder(const TemplateSearch& s, const common::Geodetic& g) {
  return s.filter().grid().CellOf(RadToDeg(g.lat), RadToDeg(g.lon));
}

TEST(TemplateSearch, PutsThePeakUnderTheImageCentre) {
  auto s = MakeSearch();
  EXPECT_GT(s->gsd_m(), 2 * 4.0 - 1e-9) << "at least twice the templates' pixel";
  EXPECT_GT(s->memory_bytes(), 0u);
  cv::RNG rng(5);
  TemplateSearchStep st;
  for (int f = 0; f < 2; ++f) {
    const CropWorld::Frame fr = Inverted(700 + 25 * f, 800, rng);
    auto r = StepAt(*s, fr, 0, f ? 60 : 0);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    st = *r;
    EXPECT_GT(st.structure, 0.3) << "a textured frame";
    ASSERT_TRUE(st.has_candidate);
    EXPECT_EQ(st.peak, CellUnder(*s, fr.truth)) << "frame " << f;
    // The candidate's body position is the truth to a few map pixels.
    const common::Geodetic body{common::DegToRad(st.body_lat_deg),
                                common::DegToRad(st.body_lon_deg), fr.truth.height};
    EXPECT_LT(common::LocalNed(fr.truth).ToNed(body).head<2>().norm(), 3 * s->gsd_m());
  }
  EXPECT_GT(st.peak_mass, 0.5);
  EXPECT_GT(st.peak_z, 5);
}

TEST(TemplateSearch, ACloudFrameOnlyMovesThePosterior) {
  auto s = MakeSearch();
  cv::RNG rng(6);
  const CropWorld& w = TheFixture().world;
  const cv::Mat cloud(w.camera().height, w.camera().width, CV_8U, cv::Scalar(200));
  const CropWorld::Frame fr = w.Shot(700, 800, cloud, {0, 0}, 800, rng);
  const std::vector<double> before = s->filter().posterior();
  auto r = StepAt(*s, fr);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(r->structure, 0.3);
  EXPECT_EQ(r->cells, 0) << "no cell scored";
  EXPECT_FALSE(r->has_candidate);
  // No delta, no evidence: the posterior is as it was.
  for (size_t c = 0; c < before.size(); ++c) {
    EXPECT_NEAR(s->filter().posterior()[c], before[c], 1e-12);
  }
}

TEST(TemplateSearch, RestartAndObserveDecideTheCellWithAFloor) {
  auto s = MakeSearch();
  const CropWorld& w = TheFixture().world;
  const common::Geodetic a = w.Ground(400, 400), b = w.Ground(1600, 1600);
  s->Restart(RadToDeg(a.lat), RadToDeg(a.lon), 30, 30, 1e-3);
  EXPECT_EQ(s->filter().Peak(), CellUnder(*s, a));
  const auto& p = s->filter().posterior();
  EXPECT_GT(*std::min_element(p.begin(), p.end()), 0) << "the floor keeps every cell alive";
  // An observation far from it moves the peak there.
  for (int i = 0; i < 2; ++i) s->Observe(RadToDeg(b.lat), RadToDeg(b.lon), 10, 1e-4);
  EXPECT_EQ(s->filter().Peak(), CellUnder(*s, b));
}

}  // namespace
}  // namespace navmark::client::search
