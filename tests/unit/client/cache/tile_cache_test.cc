#include "client/cache/tile_cache.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "support/test_files.h"

namespace navmark::client::cache {
namespace {
namespace fs = std::filesystem;

v1::GetTileResponse MakeTile(uint32_t x, int landmarks) {
  v1::GetTileResponse r;
  r.mutable_tile()->set_z(15);
  r.mutable_tile()->set_x(x);
  r.mutable_tile()->set_y(100);
  r.set_etag("\"etag-" + std::to_string(x) + "\"");
  auto* c = r.mutable_landmarks();
  for (int i = 0; i < landmarks; ++i) {
    c->add_id(i);
    c->add_lat_deg(47 + i * 1e-6);
    c->add_lon_deg(-99 + i * 1e-6);
    c->add_height_m(500);
  }
  c->set_descriptor_bytes(64);
  c->set_descriptors(std::string(static_cast<size_t>(landmarks) * 64, 'x'));
  return r;
}

v1::TileQuery Query(uint32_t k = 100) {
  v1::TileQuery q;
  q.set_kind(v1::DESCRIPTOR_KIND_BRISK);
  q.set_k(k);
  return q;
}

TEST(TileCache, RoundTripsAndKeysByQuery) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  const auto tile = MakeTile(7, 100);
  ASSERT_TRUE((*cache)->Put(tile, Query(), 1000).ok());
  auto got = (*cache)->Get({15, 7, 100}, Query());
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->response.SerializeAsString(), tile.SerializeAsString());
  EXPECT_EQ(got->fetched_unix, 1000);
  EXPECT_EQ((*cache)->Get({15, 7, 100}, Query(50)).status().code(), common::StatusCode::kNotFound);
  // Reopening sees what was written.
  auto again = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE((*again)->Get({15, 7, 100}, Query()).ok());
  EXPECT_EQ((*again)->List().size(), 1u);
}

TEST(TileCache, EvictsLeastRecentlyUsedToStayInBudget) {
  testing::TempDir dir;
  const int64_t one = static_cast<int64_t>(MakeTile(0, 1000).ByteSizeLong()) + 64;
  auto cache = TileCache::Open(dir.path(), 3 * one);
  ASSERT_TRUE(cache.ok());
  for (uint32_t x = 0; x < 3; ++x) {
    ASSERT_TRUE((*cache)->Put(MakeTile(x, 1000), Query(), 1).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // Use tile 0, so tile 1 becomes the least recently used.
  ASSERT_TRUE((*cache)->Get({15, 0, 100}, Query()).ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(3, 1000), Query(), 1).ok());
  EXPECT_LE((*cache)->bytes(), 3 * one);
  EXPECT_TRUE((*cache)->Get({15, 0, 100}, Query()).ok());
  EXPECT_EQ((*cache)->Get({15, 1, 100}, Query()).status().code(), common::StatusCode::kNotFound);
  EXPECT_TRUE((*cache)->Get({15, 2, 100}, Query()).ok());
  EXPECT_TRUE((*cache)->Get({15, 3, 100}, Query()).ok());
}

TEST(TileCache, CorruptOrTruncatedEntriesAreDroppedNeverServed) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(1, 500), Query(), 1).ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(2, 500), Query(), 1).ok());
  const auto entries = (*cache)->List();
  ASSERT_EQ(entries.size(), 2u);
  // Flip one byte deep in the payload of the first, cut the second short.
  const auto& flip = entries[0].tile.x == 1 ? entries[0] : entries[1];
  const auto& cut = entries[0].tile.x == 1 ? entries[1] : entries[0];
  {
    std::fstream f(flip.path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(flip.path) / 2));
    f.put('\x5a');
  }
  fs::resize_file(cut.path, fs::file_size(cut.path) - 10);
  auto a = (*cache)->Get({15, 1, 100}, Query());
  EXPECT_EQ(a.status().code(), common::StatusCode::kDataLoss);
  EXPECT_NE(a.status().message().find("checksum"), std::string::npos) << a.status().message();
  auto b = (*cache)->Get({15, 2, 100}, Query());
  EXPECT_EQ(b.status().code(), common::StatusCode::kDataLoss);
  EXPECT_NE(b.status().message().find("truncated"), std::string::npos) << b.status().message();
  // Dropped: the next read is a plain miss, and the bytes are gone from the budget.
  EXPECT_EQ((*cache)->Get({15, 1, 100}, Query()).status().code(), common::StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(flip.path));
  EXPECT_EQ((*cache)->bytes(), 0);
}

// Every byte of the header counts: the fetched time (bytes 16-23) and the tile it names.
TEST(TileCache, AFlippedFetchTimeByteIsCaught) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(1, 50), Query(), 1700000000).ok());
  const auto entries = (*cache)->List();
  ASSERT_EQ(entries.size(), 1u);
  for (int byte : {16, 19, 23}) {
    ASSERT_TRUE((*cache)->Put(MakeTile(1, 50), Query(), 1700000000).ok());
    std::fstream f(entries[0].path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(byte);
    const char old = static_cast<char>(f.get());
    f.seekp(byte);
    f.put(static_cast<char>(old ^ 0x10));
    f.close();
    auto got = (*cache)->Get({15, 1, 100}, Query());
    EXPECT_EQ(got.status().code(), common::StatusCode::kDataLoss) << "byte " << byte;
  }
}

TEST(TileCache, AnotherTilesSoundEntryCopiedOverAFileIsNotServed) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(1, 50), Query(), 1).ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(2, 60), Query(), 1).ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(3, 60), Query(50), 1).ok());
  fs::path one, two, three;
  for (const auto& e : (*cache)->List()) {
    (e.tile.x == 1 ? one : e.tile.x == 2 ? two : three) = e.path;
  }
  fs::copy_file(one, two, fs::copy_options::overwrite_existing);
  // The same tile under another query's name.
  fs::copy_file(three, fs::path(dir.path()) / "15" / "3" / two.filename(),
                fs::copy_options::overwrite_existing);
  auto reopened = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(reopened.ok());
  const auto rep = (*reopened)->Verify();
  EXPECT_EQ(rep.entries, 2);  // tile 1 and tile 3 under their own names
  EXPECT_EQ(rep.corrupt_dropped, 2);
  EXPECT_EQ((*reopened)->Get({15, 2, 100}, Query()).status().code(), common::StatusCode::kNotFound);
  auto got = (*reopened)->Get({15, 1, 100}, Query());
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->response.tile().x(), 1u);
}

// Files under names no tile has (huge numbers, a zoom beyond 30) are dropped, never parsed into
// a crash.
TEST(TileCache, EntriesUnderImpossibleNamesAreDropped) {
  testing::TempDir dir;
  {
    auto cache = TileCache::Open(dir.path(), 10 << 20);
    ASSERT_TRUE(cache.ok());
    ASSERT_TRUE((*cache)->Put(MakeTile(1, 20), Query(), 1).ok());
    const auto e = (*cache)->List();
    ASSERT_EQ(e.size(), 1u);
    const std::string name = fs::path(e[0].path).filename().string();
    for (const std::string bad : {"/15/9999999999/", "/99/1/", "/9999999999/1/", "/15/32768/"}) {
      fs::create_directories(dir.path() + bad);
      fs::copy_file(e[0].path, dir.path() + bad + name);
    }
  }
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  const auto rep = (*cache)->Verify();
  EXPECT_EQ(rep.entries, 1);
  EXPECT_EQ(rep.corrupt_dropped, 4);
}

TEST(TileCache, VerifyFindsCorruptionAndHalfWrittenFilesAreIgnored) {
  testing::TempDir dir;
  {
    auto cache = TileCache::Open(dir.path(), 10 << 20);
    ASSERT_TRUE(cache.ok());
    ASSERT_TRUE((*cache)->Put(MakeTile(1, 200), Query(), 1).ok());
    ASSERT_TRUE((*cache)->Put(MakeTile(2, 200), Query(), 1).ok());
    const auto e = (*cache)->List();
    std::fstream f(e[0].path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x01');
  }
  // A write that never reached its rename (power loss mid-write).
  std::ofstream(dir.path() + "/15/9/100-0000000000000000.tile.tmp.1.2") << "partial";
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  EXPECT_FALSE(fs::exists(dir.path() + "/15/9/100-0000000000000000.tile.tmp.1.2"));
  const auto rep = (*cache)->Verify();
  EXPECT_EQ(rep.entries, 1);
  EXPECT_EQ(rep.corrupt_dropped, 1);
  ASSERT_TRUE((*cache)->Clear().ok());
  EXPECT_EQ((*cache)->List().size(), 0u);
}

// Runs in the child of a death test, which exits 0 only if every check held. The cache's disk
// is a 256 KiB tmpfs mounted in a private mount namespace (a user namespace too when not root,
// so no privilege is needed and nothing is mounted outside the child).
[[noreturn]] void FillTheDiskAndCheck(const std::string& dir) {
  auto fail = [](const std::string& why) {
    std::fprintf(stderr, "disk-full check failed: %s\n", why.c_str());
    std::_Exit(1);
  };
  auto write_file = [&](const char* path, const std::string& text) {
    const int fd = ::open(path, O_WRONLY | O_CLOEXEC);
    if (fd < 0 || ::write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size()))
      fail(std::string("cannot write ") + path + ": " + std::strerror(errno));
    ::close(fd);
  };
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  if (unshare(uid == 0 ? CLONE_NEWNS : CLONE_NEWUSER | CLONE_NEWNS) != 0) {
    fail(std::string("unshare: ") + std::strerror(errno) +
         " (this test needs mount namespaces: root, or unprivileged user namespaces enabled)");
  }
  if (uid != 0) {
    write_file("/proc/self/setgroups", "deny");
    write_file("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1");
    write_file("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1");
  }
  if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
    fail(std::string("making / private: ") + std::strerror(errno));
  if (mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") != 0)
    fail(std::string("mounting a tmpfs: ") + std::strerror(errno));

  const int64_t fetched = 1700000000;
  int stored = 0;
  common::Status full;
  {
    auto cache = TileCache::Open(dir, 64 << 20);  // a budget far above the disk
    if (!cache.ok()) fail(cache.status().ToString());
    for (uint32_t x = 0; x < 100 && full.ok(); ++x) {
      full = (*cache)->Put(MakeTile(x, 200), Query(), fetched + x);
      if (full.ok()) ++stored;
    }
    if (full.ok()) fail("100 entries of 16 kB fit on a 256 KiB disk");
    if (stored < 3) fail("only " + std::to_string(stored) + " entries fit before the disk filled");
    if (full.code() != common::StatusCode::kResourceExhausted ||
        full.message().find("disk is full") == std::string::npos) {
      fail("a full disk was reported as " + full.ToString());
    }
    // Rewriting an entry (the server confirmed it) on a full disk fails and keeps the old one.
    if ((*cache)->Touch({15, 0, 100}, Query(), fetched + 1000).ok())
      fail("a rewrite succeeded on a full disk");
    for (int x = 0; x < stored; ++x) {
      auto got = (*cache)->Get({15, static_cast<uint32_t>(x), 100}, Query());
      if (!got.ok()) fail("entry " + std::to_string(x) + ": " + got.status().ToString());
      if (got->response.SerializeAsString() != MakeTile(x, 200).SerializeAsString() ||
          got->fetched_unix != fetched + x) {
        fail("entry " + std::to_string(x) + " changed");
      }
    }
  }
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp.") != std::string::npos)
      fail("a half-written file was left: " + e.path().string());
  }
  // Reopened, every entry verifies; a budget below the free space makes room for new entries.
  auto again = TileCache::Open(dir, 64 << 20);
  if (!again.ok()) fail(again.status().ToString());
  const auto rep = (*again)->Verify();
  if (rep.entries != stored || rep.corrupt_dropped != 0) {
    fail("verify after the disk filled: " + std::to_string(rep.entries) + " entries, " +
         std::to_string(rep.corrupt_dropped) + " corrupt, of " + std::to_string(stored));
  }
  const int64_t per_entry = rep.bytes / stored;
  auto smaller = TileCache::Open(dir, per_entry * (stored - 2) + per_entry / 2);
  if (!smaller.ok()) fail(smaller.status().ToString());
  const auto put = (*smaller)->Put(MakeTile(500, 200), Query(), fetched);
  if (!put.ok()) fail("after a lower budget evicted two entries: " + put.ToString());
  std::fprintf(stderr, "the cache held on a full disk: %d entries intact\n", stored);
  std::_Exit(0);
}

// Disk full while caching (issue: faults): the write that does not fit fails with a clear
// RESOURCE_EXHAUSTED, leaves no partial file, and every entry cached before stays sound.
TEST(TileCacheDeathTest, AFullDiskKeepsEveryOldEntrySound) {
  testing::TempDir dir;
  EXPECT_EXIT(FillTheDiskAndCheck(dir.path()), ::testing::ExitedWithCode(0),
              "the cache held on a full disk");
}

}  // namespace
}  // namespace navmark::client::cache
