// The flight recorder survives power loss: a writer killed in the middle of a record leaves
// every complete record readable and the torn one detected and dropped; reopening appends
// after the intact records; damage is reported, not skipped over.
#include "client/recorder/flight_journal.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "support/test_files.h"

namespace navmark::client::recorder {
namespace {

// Frame k's sets, reproducible from k alone so a reader can check every record.
FrameObservations FrameOf(int64_t k) {
  std::mt19937_64 rng(k);
  FrameObservations o;
  o.frame = k;
  o.time_s = 0.5 * k;
  const int n = 2000 + int(rng() % 3000);
  for (int i = 0; i < n; ++i) o.queried.push_back(int64_t(rng() % 5'000'000) + 1);
  std::sort(o.queried.begin(), o.queried.end());
  for (int i = 0; i < n; i += 37) o.inliers.push_back(o.queried[i]);
  for (int i = 5; i < n; i += 53) o.outliers.push_back(o.queried[i]);
  return o;
}

TEST(FlightJournal, RoundTripsAndReopensForAppend) {
  testing::TempDir dir;
  const std::string path = dir.Path("flight.journal");
  {
    auto j = FlightJournal::Open(path, "flight-7");
    ASSERT_TRUE(j.ok()) << j.status().ToString();
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(j->Append(FrameOf(k)).ok());
  }
  {
    auto j = FlightJournal::Open(path, "flight-7");
    ASSERT_TRUE(j.ok());
    EXPECT_EQ(j->recovered(), 5);
    for (int k = 5; k < 8; ++k) ASSERT_TRUE(j->Append(FrameOf(k)).ok());
  }
  auto r = ReadJournal(path);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->flight_id, "flight-7");
  ASSERT_EQ(r->records.size(), 8u);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(r->records[k], FrameOf(k)) << k;
  EXPECT_EQ(r->torn_bytes, 0);
  // Compact: sorted ids as varint deltas, a few bytes each rather than eight.
  const auto bytes = std::filesystem::file_size(path);
  size_t ids = 0;
  for (const auto& rec : r->records)
    ids += rec.queried.size() + rec.inliers.size() + rec.outliers.size();
  EXPECT_LT(double(bytes) / ids, 3.5);
  // Another flight's journal is refused.
  EXPECT_EQ(FlightJournal::Open(path, "flight-8").status().code(),
            common::StatusCode::kFailedPrecondition);
}

TEST(FlightJournal, TornAndDamagedRecords) {
  testing::TempDir dir;
  const std::string path = dir.Path("j");
  {
    auto j = FlightJournal::Open(path, "f");
    ASSERT_TRUE(j.ok());
    for (int k = 0; k < 10; ++k) ASSERT_TRUE(j->Append(FrameOf(k)).ok());
  }
  const auto full = std::filesystem::file_size(path);
  // Cut the last record in half: nine come back, the tenth is reported torn.
  std::filesystem::resize_file(path, full - 1000);
  auto r = ReadJournal(path);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->records.size(), 9u);
  EXPECT_GT(r->torn_bytes, 0);
  EXPECT_NE(r->damage.find("cut short"), std::string::npos);
  // Reopening cuts the torn tail and continues with record 9.
  {
    auto j = FlightJournal::Open(path, "f");
    ASSERT_TRUE(j.ok());
    EXPECT_EQ(j->recovered(), 9);
    EXPECT_GT(j->dropped_bytes(), 0);
    ASSERT_TRUE(j->Append(FrameOf(9)).ok());
  }
  r = ReadJournal(path);
  ASSERT_EQ(r->records.size(), 10u);
  EXPECT_EQ(r->records[9], FrameOf(9));
  // Flip one byte inside record 4: records 0-3 read, and the damage is named.
  const auto size = std::filesystem::file_size(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0);
    std::string data((std::istreambuf_iterator<char>(f)), {});
    // Find record 4 by reading the intact prefix of a 4-record journal.
    size_t pos = 0;
    for (int k = 0; k <= 4; ++k) pos = data.find("NMRC", pos + 1);  // record 4's header
    ASSERT_NE(pos, std::string::npos);
    f.seekp(std::streamoff(pos + 40));
    f.put(char(data[pos + 40] ^ 0x5A));
  }
  EXPECT_EQ(std::filesystem::file_size(path), size);
  r = ReadJournal(path);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->records.size(), 4u);
  EXPECT_NE(r->damage.find("record 4"), std::string::npos) << r->damage;
}

// A record whose checksum holds (a journal written by something else, or crafted) but whose id
// deltas overflow int64 is refused as undecodable, not wrapped into unsorted ids (found by
// fuzz/fuzz_flight_journal.cc: signed overflow in the delta sum).
TEST(FlightJournal, ACheckedRecordWithOverflowingIdsIsRefused) {
  auto varint = [](std::string& s, uint64_t v) {
    for (; v >= 0x80; v >>= 7) s += char(v | 0x80);
    s += char(v);
  };
  auto journal = [&](uint64_t delta) {
    std::string payload(16, '\0');           // frame 0, time 0
    varint(payload, 2);                      // two queried ids:
    varint(payload, 2 * 95577);              //   95577 (zigzag)
    varint(payload, delta);                  //   and 95577 + delta
    varint(payload, 0), varint(payload, 0);  // no inliers, no outliers
    std::string f = "NMJ1";
    f += std::string("\1\0", 2) + "f";
    const uint32_t magic = 0x4352'4D4E, len = uint32_t(payload.size());
    const uint64_t seq = 0;
    f.append(reinterpret_cast<const char*>(&magic), 4)
        .append(reinterpret_cast<const char*>(&len), 4);
    f.append(reinterpret_cast<const char*>(&seq), 8) += payload;
    XXH3_state_t* st = XXH3_createState();
    XXH3_64bits_reset(st);
    XXH3_64bits_update(st, &seq, 8);
    XXH3_64bits_update(st, payload.data(), payload.size());
    const uint64_t sum = XXH3_64bits_digest(st);
    XXH3_freeState(st);
    return f.append(reinterpret_cast<const char*>(&sum), 8);
  };
  testing::TempDir dir;
  const std::string path = dir.Path("j");
  std::ofstream(path, std::ios::binary) << journal(5);  // a sound record first: it reads
  auto ok = ReadJournal(path);
  ASSERT_TRUE(ok.ok());
  ASSERT_EQ(ok->records.size(), 1u);
  EXPECT_EQ(ok->records[0].queried, (std::vector<int64_t>{95577, 95582}));
  for (uint64_t delta : {uint64_t(INT64_MAX) - 10, uint64_t(INT64_MAX) + 1, ~uint64_t(0)}) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << journal(delta);
    auto r = ReadJournal(path);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->records.size(), 0u) << "delta " << delta;
    EXPECT_NE(r->damage.find("record 0 passes its checksum but cannot be decoded"),
              std::string::npos)
        << r->damage;
    EXPECT_EQ(r->valid_bytes + r->torn_bytes, int64_t(std::filesystem::file_size(path)));
  }
}

TEST(FlightJournal, PowerLostAtAnyByteKeepsEveryCompleteRecord) {
  testing::TempDir dir;
  const std::string path = dir.Path("j");
  std::vector<uint64_t> ends;  // file size after each record
  {
    auto j = FlightJournal::Open(path, "f");
    ASSERT_TRUE(j.ok());
    for (int k = 0; k < 12; ++k) {
      ASSERT_TRUE(j->Append(FrameOf(k)).ok());
      ends.push_back(std::filesystem::file_size(path));
    }
  }
  std::ifstream in(path, std::ios::binary);
  const std::string full((std::istreambuf_iterator<char>(in)), {});
  std::mt19937_64 rng(9);
  for (int t = 0; t < 60; ++t) {
    const size_t cut = 6 + rng() % (full.size() - 6);
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(full.data(), std::streamsize(cut));
    }
    auto r = ReadJournal(path);
    ASSERT_TRUE(r.ok());
    const size_t complete = size_t(std::upper_bound(ends.begin(), ends.end(), cut) - ends.begin());
    ASSERT_EQ(r->records.size(), complete) << "cut at byte " << cut;
    for (size_t k = 0; k < complete; ++k) ASSERT_EQ(r->records[k], FrameOf(int64_t(k)));
    EXPECT_EQ(r->torn_bytes == 0, complete > 0 ? cut == ends[complete - 1] : false);
  }
}

TEST(FlightJournal, WriterKilledMidRecordLosesOnlyThatRecord) {
  testing::TempDir dir;
  for (int round = 0; round < 4; ++round) {
    const std::string path = dir.Path("kill" + std::to_string(round));
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      auto j = FlightJournal::Open(path, "killed");
      if (!j.ok()) _exit(2);
      for (int64_t k = 0;; ++k) {
        if (!j->Append(FrameOf(k)).ok()) _exit(3);
      }
    }
    // Let it write for a while, then cut the power at an arbitrary moment.
    std::this_thread::sleep_for(std::chrono::milliseconds(150 + 37 * round));
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    auto r = ReadJournal(path);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_GT(r->records.size(), 0u);
    for (size_t k = 0; k < r->records.size(); ++k) {
      ASSERT_EQ(r->records[k], FrameOf(int64_t(k))) << "record " << k << " of round " << round;
    }
    // What follows the intact records is at most one torn record.
    EXPECT_LT(r->torn_bytes, 24 + 64 * 1024) << r->damage;
  }
}

}  // namespace
}  // namespace navmark::client::recorder
