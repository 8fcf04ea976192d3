// The onboard navigator driven directly, frame by frame, without the command line: a flight
// over a synthetic world whose landmarks sit in a real tile cache. With the INS kilometres
// off, the search runs, hands over, and fine tracking fixes the position and keeps it while
// the prior is carried by the INS delta; every frame is in the journal.
//
// The world needs no simulator (this test runs in the onboard-only build): support/crop_world.h.
#include "client/navigator.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "client/recorder/flight_journal.h"
#include "common/tiles.h"
#include "support/crop_world.h"
#include "support/test_files.h"

namespace navmark::client {
namespace {
namespace fs = std::filesystem;
using common::DegToRad;
using common::RadToDeg;

constexpr int kZoom = testing::CropWorld::kZoom;
constexpr int kPxPerFrame = 25;  // flying east 60 m between frames
using World = testing::CropWorld;
using Frame = World::Frame;

const World& TheWorld() { return World::WithLandmarks(common::DescriptorKind::kBrisk); }

// Flying east at 60 m/s, a frame a second, level and north up; the INS is `ins_off` (north,
// east m) off the truth with a sigma of `sigma` m, and its delta between frames exact.
std::vector<Frame> Flight(int frames, Eigen::Vector2d ins_off, double sigma) {
  const World& w = TheWorld();
  cv::RNG rng(17);
  std::vector<Frame> out;
  for (int f = 0; f < frames; ++f) {
    const int u0 = 500 + kPxPerFrame * f, v0 = 700;
    // The camera's view: the crop, slightly blurred, with read-out noise.
    cv::Mat view;
    cv::GaussianBlur(w.image()(cv::Rect(u0, v0, w.camera().width, w.camera().height)), view,
                     cv::Size(0, 0), 0.5);
    out.push_back(w.Shot(u0, v0, view, ins_off, sigma, rng));
  }
  return out;
}

NavigatorOptions Options(bool search) {
  return TheWorld().Navigation(common::DescriptorKind::kBrisk, search);
}

TEST(Navigator, SearchesHandsOverAndTracksFromAKilometreOff) {
  const World& w = TheWorld();
  const std::vector<Frame> flight = Flight(10, {-700, 900}, 800);
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  const std::string journal = w.dir().Path("search.journal");
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0),
                              Options(true), flight[0].ins, journal, "search-flight");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  ASSERT_NE((*nav)->search(), nullptr);
  int handover = -1, fixes = 0;
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    EXPECT_TRUE(o->searched) << "the search runs on every frame";
    if (handover < 0) {
      if (!o->handover) {
        EXPECT_FALSE(o->tracked);
        EXPECT_EQ(o->reason(), "searching");
        continue;
      }
      handover = int(f);
    } else {
      EXPECT_FALSE(o->handover) << "tracking holds: no second handover at frame " << f;
      EXPECT_TRUE(o->tracked);
    }
    if (o->fix()) {
      ++fixes;
      // The INS is 1.1 km off; the fix is within metres of the truth.
      EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 15)
          << "frame " << f;
    }
  }
  ASSERT_GE(handover, 0) << "no handover in " << flight.size() << " frames";
  EXPECT_LE(handover, 4);
  EXPECT_GE(fixes, int(flight.size()) - handover - 1) << "tracking after the handover";
  // One journal record per frame; searching frames queried nothing, fixes name their inliers.
  auto j = recorder::ReadJournal(journal);
  ASSERT_TRUE(j.ok());
  EXPECT_EQ(j->flight_id, "search-flight");
  ASSERT_EQ(j->records.size(), flight.size());
  for (int f = 0; f < handover; ++f) EXPECT_TRUE(j->records[f].queried.empty());
  EXPECT_FALSE(j->records[handover].queried.empty());
  EXPECT_FALSE(j->records.back().inliers.empty());
  EXPECT_TRUE((*nav)->damaged_tiles().empty());
}

TEST(Navigator, TracksFromTheInsPriorWithoutSearch) {
  const World& w = TheWorld();
  const std::vector<Frame> flight = Flight(4, {20, -15}, 30);
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  auto nav =
      Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(false),
                       flight[0].ins, w.dir().Path("plain.journal"), "plain");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  EXPECT_EQ((*nav)->search(), nullptr);
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    EXPECT_FALSE(o->searched);
    ASSERT_TRUE(o->fix()) << "frame " << f << ": " << o->reason() << " (tiles " << o->locate.tiles
                          << ", missing " << o->locate.tiles_missing << ", landmarks "
                          << o->locate.landmarks << ", keypoints " << o->locate.keypoints
                          << ", candidates " << o->locate.track.candidates << ")";
    EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 10);
  }
}

// Over a tile that holds no landmarks (water, a field without texture) the terrain height
// comes from the nearest tiles that do, and the frame is tracked from the rest of its
// footprint, not refused as "not preloaded".
TEST(Navigator, TracksOverATileWithoutLandmarks) {
  const World& w = TheWorld();
  const std::vector<Frame> flight = Flight(3, {20, -15}, 30);
  const std::string dir = w.dir().Path("holed-cache");
  fs::copy(w.cache_dir(), dir, fs::copy_options::recursive);
  auto cache = cache::TileCache::Open(dir, int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  for (const Frame& f : flight) {
    auto t = common::TileForLonLat(f.ins.lon_deg, f.ins.lat_deg, kZoom);
    ASSERT_TRUE(t.ok());
    v1::GetTileResponse empty;
    empty.mutable_tile()->set_z(t->z);
    empty.mutable_tile()->set_x(t->x);
    empty.mutable_tile()->set_y(t->y);
    empty.set_etag("\"2\"");
    empty.mutable_landmarks()->set_descriptor_bytes(64);
    ASSERT_TRUE((*cache)->Put(empty, w.query(), 2).ok());
  }
  auto nav =
      Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), Options(false),
                       flight[0].ins, w.dir().Path("holed.journal"), "holed");
  ASSERT_TRUE(nav.ok()) << nav.status().ToString();
  for (size_t f = 0; f < flight.size(); ++f) {
    auto o = (*nav)->Step(int64_t(f), double(f), flight[f].grey, flight[f].ins);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    ASSERT_TRUE(o->fix()) << "frame " << f << ": " << o->reason();
    EXPECT_LT(common::HorizontalDistance(flight[f].truth, o->locate.track.body), 10);
  }
}

TEST(Navigator, RefusesWhatItCannotNavigateWith) {
  const World& w = TheWorld();
  const std::vector<Frame> flight = Flight(1, {0, 0}, 30);
  auto cache = cache::TileCache::Open(w.cache_dir(), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  NavigatorOptions sift = Options(false);
  sift.kind = common::DescriptorKind::kSift;
  auto a = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0), sift,
                            flight[0].ins, w.dir().Path("a.journal"), "a");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("sift"), std::string::npos);
  // The search over an area the cache does not hold.
  InsSample far = flight[0].ins;
  far.lat_deg += 1;
  auto b = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0),
                            Options(true), far, w.dir().Path("b.journal"), "b");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), common::StatusCode::kFailedPrecondition);
  EXPECT_NE(b.status().message().find("preload"), std::string::npos);
}

// The rule for damaged cache entries, end to end: the flight goes on, the tiles are named.
TEST(Navigator, DamagedCacheEntriesAreReportedNotFatal) {
  const World& w = TheWorld();
  testing::TempDir copy;
  fs::copy(w.cache_dir(), copy.Path("cache"), fs::copy_options::recursive);
  for (const auto& e : fs::recursive_directory_iterator(copy.Path("cache"))) {
    if (!e.is_regular_file()) continue;
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(fs::file_size(e.path()) / 2));
    f.put('\x7f');
  }
  auto cache = cache::TileCache::Open(copy.Path("cache"), int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  const std::vector<Frame> flight = Flight(1, {0, 0}, 30);
  auto nav = Navigator::Start(cache->get(), w.camera(), common::CameraMount::Downward(0),
                              Options(false), flight[0].ins, copy.Path("j"), "damaged");
  ASSERT_TRUE(nav.ok());
  auto o = (*nav)->Step(0, 0, flight[0].grey, flight[0].ins);
  ASSERT_TRUE(o.ok()) << "a damaged entry must not stop the flight: " << o.status().ToString();
  EXPECT_FALSE(o->fix());
  EXPECT_NE(o->reason().find("preload"), std::string::npos) << o->reason();
  EXPECT_FALSE((*nav)->damaged_tiles().empty());
}

}  // namespace
}  // namespace navmark::client
