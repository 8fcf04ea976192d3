// The navigator's wide-area search over template landmarks (client/search/template_search.h),
// driven frame by frame without the command line, in the onboard-only build: a 4.8 x 4.8 km
// world whose templates sit in a real tile cache, flown by a nadir camera that sees crops of
// the world image (as in navigator_test.cc) in "another year's" appearance: contrast inverted
// and gamma-changed, which no binary keypoint descriptor survives but oriented gradients do.
// From an INS 1.1 km off the search finds the aircraft, hands over to template tracking and
// tracks; after a stretch of cloud that breaks the lock while the INS drifts, it finds itself
// again without a restart.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "client/navigator.h"
#include "client/recorder/flight_journal.h"
#include "common/tiles.h"
#include "support/crop_world.h"
#include "support/test_files.h"

namespace navmark::client {
namespace {
using common::DegToRad;
using common::RadToDeg;

constexpr int kZoom = testing::CropWorld::kZoom;
constexpr int kPxPerFrame = 25;  // flying east 60 m between frames
using World = testing::CropWorld;
using Frame = World::Frame;

const World& TheWorld() { return World::WithLandmarks(common::DescriptorKind::kTemplate); }

// Flying east at 60 m/s, a frame a second, level and north up, the view in another year's
// appearance (inverted, gamma 0.7); `cloud(f)`: frame f sees only cloud (uniform grey). The INS
// is `ins_off` (north, east m) off the truth plus `drift(f)` metres east, with a sigma of
// `sigma` m and a delta it believes exact (1 m^2 a frame).
template <typename Cloud, typename Drift>
std::vector<Frame> Flight(int frames, Eigen::Vector2d ins_off, double sigma, Cloud cloud,
                          Drift drift) {
  const World& w = TheWorld();
  cv::RNG rng(23);
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i)
    lut.at<uint8_t>(i) = uint8_t(255 * std::pow((255 - i) / 255.0, 0.7));
  std::vector<Frame> out;
  for (int f = 0; f < frames; ++f) {
    const int u0 = 300 + kPxPerFrame * f, v0 = 700;
    cv::Mat view;
    if (cloud(f)) {
      view = cv::Mat(w.camera().height, w.camera().width, CV_8U, cv::Scalar(200));
    } else {
      cv::LUT(w.image()(cv::Rect(u0, v0, w.camera().width, w.camera().height)), lut, view);
      cv::GaussianBlur(view, view, cv::Size(0, 0), 0.6);
    }
    out.push_back(w.Shot(u0, v0, view, ins_off + Eigen::Vector2d(0, drift(f)), sigma, rng));
  }
  return out;
}

NavigatorOptions Options() {
  return TheWorld().Navigation(common::DescriptorKind::kTemplate, true);
}

TEST(NavigatorTemplateSearch, FindsTheAircraftOverAMapOfAnotherAppearance) {
  const World& w = TheWorld();
  const auto flight = Flight(
      12, {-700, 900}, 800, [](int) { return false; }, [](int) { return 0.0; });
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  const std::string journal = w.dir().Path("search.journal");
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(),
                              flight[0].ins, journal, "template-search");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  EXPECT_EQ((*nav)->search(), nullptr);
  const search::TemplateSearch* ts = (*nav)->template_search();
  ASSERT_NE(ts, nullptr);
  ASSERT_NE((*nav)->search_filter(), nullptr);
  EXPECT_LT(ts->unmapped_fraction(), 0.3);
  int handover = -1, fixes = 0;
  NavOutcome last_nav;
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    EXPECT_TRUE(o->searched) << "the search runs on every frame";
    ASSERT_TRUE(o->nav.valid);
    last_nav = o->nav;
    if (handover < 0) {
      if (!o->handover) {
        EXPECT_FALSE(o->tracked);
        EXPECT_TRUE(o->event == "searching" || o->event == "candidate") << o->event;
        EXPECT_FALSE(o->search.confident);
        continue;
      }
      handover = int(f);
      EXPECT_EQ(o->event, "handover");
      EXPECT_TRUE(o->search.confident);
      EXPECT_GT(o->search.check_inliers, 12);
    } else {
      EXPECT_FALSE(o->handover) << "tracking holds: no second handover at frame " << f;
      EXPECT_EQ(o->event, "tracking");
    }
    ASSERT_TRUE(o->tracked);
    if (o->fix()) {
      ++fixes;
      EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 15)
          << "frame " << f;
    }
  }
  ASSERT_GE(handover, 0) << "never found in " << flight.size() << " frames";
  EXPECT_EQ(last_nav.fix, "used") << last_nav.fix_reason;
  EXPECT_LT(common::HorizontalDistance(flight.back().truth, last_nav.position), 15)
      << "the navigation solution follows the fixes";
  EXPECT_LT(std::sqrt(last_nav.cov_ned(0, 0)), 20) << "and knows it";
  EXPECT_LE(handover, 3) << "a candidate and its confirmation take two frames";
  EXPECT_GE(fixes, int(flight.size()) - handover - 1);
  // The peak follows the track.
  const auto& grid = (*nav)->search_filter()->grid();
  const common::Geodetic centre = flight.back().truth;
  EXPECT_EQ(grid.CellOf(RadToDeg(centre.lat), RadToDeg(centre.lon)),
            (*nav)->search_filter()->Peak());
  // Searching frames queried nothing; from the handover on each frame names its templates.
  auto j = recorder::ReadJournal(journal);
  ASSERT_TRUE(j.ok());
  ASSERT_EQ(j->records.size(), flight.size());
  for (int f = 0; f < handover; ++f) EXPECT_TRUE(j->records[f].queried.empty());
  EXPECT_FALSE(j->records[size_t(handover)].inliers.empty());
}

TEST(NavigatorTemplateSearch, FindsItselfAgainAfterCloudBrokeTheLock) {
  const World& w = TheWorld();
  // Clear for 5 frames, then 14 of cloud while the INS drifts 25 m a frame east without
  // knowing it (the carried prior ends 350 m off, beyond what tracking searches), then clear.
  auto cloudy = [](int f) { return f >= 5 && f < 19; };
  auto drift = [](int f) { return 25.0 * std::clamp(f - 5, 0, 14); };
  const auto flight = Flight(30, {-700, 900}, 800, cloudy, drift);
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(),
                              flight[0].ins, w.dir().Path("cloud.journal"), "cloud");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  std::vector<int> handovers;
  int lost = -1, fixes_after = 0;
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    if (o->handover) {
      handovers.push_back(int(f));
      // After the cloud the INS has drifted 350 m beyond what it claims: the solution refuses
      // the search's handover, and restarts there (saying why) rather than lose the aircraft.
      if (handovers.size() == 2) {
        EXPECT_EQ(o->nav.fix, "reset") << o->nav.fix_reason;
        EXPECT_NE(o->nav.fix_reason.find("drifted beyond its error model"), std::string::npos);
      }
    }
    if (o->event == "lost") lost = int(f);
    if (cloudy(int(f))) {
      EXPECT_FALSE(o->fix()) << "a fix in cloud at frame " << f;
    }
    if (o->fix()) {
      EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 15)
          << "frame " << f;
      if (f >= 19) ++fixes_after;
    }
  }
  ASSERT_EQ(handovers.size(), 2u) << "one handover at the start, one after the cloud";
  EXPECT_LE(handovers[0], 3);
  // Lock is lost once the carry runs out: tracking tries frames 5-15 from the last fix (frame
  // 4), the first frame after them restarts the search.
  EXPECT_EQ(lost, 4 + 11 + 1);
  EXPECT_GE(handovers[1], 19);
  EXPECT_LE(handovers[1], 19 + 3) << "found again within a few clear frames";
  EXPECT_GE(fixes_after, 30 - handovers[1] - 1);
}

// An INS that knows itself well (sigma 120 m) gets a small search, which the aircraft flies out
// of: when the lock breaks in cloud 960 m east of where the search was built, its restart lies
// beyond the grid, and the search is built again around the navigation solution from the cache.
TEST(NavigatorTemplateSearch, IsBuiltAgainWhenTheAircraftFliesOutOfIt) {
  const World& w = TheWorld();
  auto cloudy = [](int f) { return f >= 5 && f < 19; };
  const auto flight = Flight(30, {60, -90}, 120, cloudy, [](int) { return 0.0; });
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(),
                              flight[0].ins, w.dir().Path("rebuild.journal"), "rebuild");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  {
    const auto& grid = (*nav)->search_filter()->grid();
    const common::Geodetic end = flight.back().truth;
    ASSERT_LT(grid.CellOf(RadToDeg(end.lat), RadToDeg(end.lon)), 0)
        << "the flight's end must lie outside the first search for this test to mean anything";
  }
  std::vector<int> handovers, rebuilt;
  int lost = -1, fixes_after = 0;
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    if (o->handover) handovers.push_back(int(f));
    if (o->search_rebuilt) rebuilt.push_back(int(f));
    if (o->event == "lost") lost = int(f);
    if (o->fix()) {
      EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 15)
          << "frame " << f;
      if (f >= 19) ++fixes_after;
    }
  }
  EXPECT_EQ(lost, 4 + 11 + 1);
  ASSERT_EQ(rebuilt.size(), 1u) << "built again once, when the lock broke, not on every frame";
  EXPECT_EQ(rebuilt[0], lost);
  ASSERT_EQ(handovers.size(), 2u);
  EXPECT_GE(handovers[1], 19);
  EXPECT_LE(handovers[1], 19 + 3) << "found again in the new search within a few clear frames";
  EXPECT_GE(fixes_after, 30 - handovers[1] - 1);
  const auto& grid = (*nav)->search_filter()->grid();
  const common::Geodetic end = flight.back().truth;
  EXPECT_EQ(grid.CellOf(RadToDeg(end.lat), RadToDeg(end.lon)), (*nav)->search_filter()->Peak())
      << "the new search's peak follows the aircraft";
}

// An extent the cache holds only part of is searched over that part, and the search says how
// much it could not see.
TEST(NavigatorTemplateSearch, SearchesWhatIsCachedAndSaysWhatIsNot) {
  const World& w = TheWorld();
  const auto flight = Flight(
      8, {-700, 900}, 800, [](int) { return false; }, [](int) { return 0.0; });
  testing::TempDir copy;
  const std::string dir = copy.Path("cache");
  std::filesystem::copy(w.cache_dir(), dir, std::filesystem::copy_options::recursive);
  auto cache = cache::TileCache::Open(dir, int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  // The tiles east of the flight's end hold nothing.
  const common::Geodetic east = w.Ground(1500, 0);
  auto cut = common::TileForLonLat(RadToDeg(east.lon), RadToDeg(east.lat), kZoom);
  ASSERT_TRUE(cut.ok());
  int emptied = 0;
  for (const auto& key : (*cache)->List()) {
    if (key.tile.x < cut->x) continue;
    v1::GetTileResponse empty;
    empty.mutable_tile()->set_z(key.tile.z);
    empty.mutable_tile()->set_x(key.tile.x);
    empty.mutable_tile()->set_y(key.tile.y);
    empty.set_etag("\"2\"");
    empty.mutable_landmarks()->set_descriptor_bytes(1024);
    ASSERT_TRUE((*cache)->Put(empty, w.query(), 2).ok());
    ++emptied;
  }
  ASSERT_GT(emptied, 0);
  auto whole = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(whole.ok());
  auto full = Navigator::Start(whole->get(), w.camera(), common::CameraMount::Downward(0),
                               Options(), flight[0].ins, copy.Path("full.journal"), "full");
  auto part = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0),
                               Options(), flight[0].ins, copy.Path("part.journal"), "part");
  ASSERT_TRUE(full.ok() && part.ok());
  EXPECT_GT((*part)->template_search()->unmapped_fraction(),
            (*full)->template_search()->unmapped_fraction() + 0.1);
  int fixes = 0;
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*part)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    if (o->fix()) {
      ++fixes;
      EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 15)
          << "frame " << f;
    }
  }
  EXPECT_GE(fixes, int(flight.size()) - 4) << "found over the part that is cached";
}

TEST(NavigatorTemplateSearch, RefusesAnExtentWithoutTemplates) {
  const World& w = TheWorld();
  const auto flight = Flight(
      1, {0, 0}, 800, [](int) { return false; }, [](int) { return 0.0; });
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  InsSample far = flight[0].ins;
  far.lat_deg += 1;
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(),
                              far, w.dir().Path("far.journal"), "far");
  ASSERT_FALSE(nav.ok());
  EXPECT_EQ(nav.status().code(), common::StatusCode::kFailedPrecondition);
  EXPECT_NE(nav.status().message().find("preload"), std::string::npos);
}

}  // namespace
}  // namespace navmark::client
