#include "client/live/frame_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/test_files.h"

namespace navmark::client::live {
namespace {
namespace fs = std::filesystem;

void Put(const fs::path& dir, const std::string& name) {
  const fs::path tmp = dir / ("." + name + ".tmp");
  std::ofstream(tmp) << "png";
  fs::rename(tmp, dir / name);
}

TEST(FrameFolder, TimesFramesByTheirNames) {
  EXPECT_EQ(TimeFromFrameName("12.500000.png"), 12.5);
  EXPECT_EQ(TimeFromFrameName("7.png"), 7.0);
  EXPECT_FALSE(TimeFromFrameName("frame_0001.png"));
  EXPECT_FALSE(TimeFromFrameName("1.2.3.png"));
  EXPECT_FALSE(TimeFromFrameName(".12.png.tmp"));
  EXPECT_FALSE(TimeFromFrameName("12.jpg"));
}

TEST(FrameFolder, GivesTheNewestFrameAndCountsThePassedOver) {
  navmark::testing::TempDir tmp;
  const fs::path dir = tmp.path();
  auto folder = FrameFolder::Watch(dir.string());
  ASSERT_TRUE(folder.ok()) << folder.status().message();
  int64_t dropped = 0;
  auto none = folder->Newest(10, &dropped);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(*none);
  Put(dir, "1.000000.png");
  Put(dir, "3.000000.png");
  Put(dir, "2.000000.png");
  std::ofstream(dir / "notes.txt") << "not a frame";
  auto got = folder->Newest(100, &dropped);
  ASSERT_TRUE(got.ok());
  ASSERT_TRUE(*got);
  EXPECT_TRUE((*got)->timed);
  EXPECT_EQ((*got)->time_s, 3.0);
  EXPECT_EQ(dropped, 2);
  Put(dir, "camera-0004.png");  // untimed: timed by its arrival
  got = folder->Newest(100, &dropped);
  ASSERT_TRUE(got.ok() && *got);
  EXPECT_FALSE((*got)->timed);
  EXPECT_EQ(fs::path((*got)->path).filename(), "camera-0004.png");
  EXPECT_EQ(dropped, 2);
}

TEST(FrameFolder, SaysWhenTheFolderIsMissingOrGoes) {
  auto missing = FrameFolder::Watch("/nonexistent/camera");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("does not exist"), std::string::npos);
  navmark::testing::TempDir tmp;
  const fs::path dir = tmp.Path("camera");
  fs::create_directories(dir);
  auto folder = FrameFolder::Watch(dir.string());
  ASSERT_TRUE(folder.ok());
  fs::remove_all(dir);
  int64_t dropped = 0;
  auto r = folder->Newest(100, &dropped);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("was removed"), std::string::npos);
}

}  // namespace
}  // namespace navmark::client::live
