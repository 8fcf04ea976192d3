// Post-flight upload against a real server and PostGIS: the journal's sets arrive as the
// multiplicities eq. 75-79 define, NavRank follows eq. 80 at once, a second upload changes
// nothing, and an upload cut short resumes where it stopped.
#include "client/recorder/upload.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "client/recorder/flight_journal.h"
#include "common/navrank.h"
#include "support/service_fixture.h"

namespace navmark::client::recorder {
namespace {

class UploadTest : public testing::ServiceFixture {
 protected:
  std::vector<int64_t> Ids(int n) {
    std::vector<int64_t> ids;
    const std::string csv = db_.Scalar(
        "SELECT string_agg(id::text, ',' ORDER BY id) FROM "
        "(SELECT id FROM landmarks ORDER BY id LIMIT " +
        std::to_string(n) + ") x");
    std::stringstream ss(csv);
    for (std::string s; std::getline(ss, s, ',');) ids.push_back(std::stoll(s));
    return ids;
  }
};

TEST_F(UploadTest, MultiplicitiesArriveOnceAndNavRankFollows) {
  const auto ids = Ids(12);
  ASSERT_EQ(ids.size(), 12u);
  const std::string journal = dir_.Path("flight.journal");
  {
    auto j = FlightJournal::Open(journal, "test flight 1");
    ASSERT_TRUE(j.ok());
    // Three frames: every landmark queried each time; ids[0..3] inliers every time, ids[4..5]
    // outliers twice, ids[6] an inlier once.
    for (int f = 0; f < 3; ++f) {
      FrameObservations o;
      o.frame = f;
      o.queried = ids;
      o.inliers = {ids[0], ids[1], ids[2], ids[3]};
      if (f < 2) o.outliers = {ids[4], ids[5]};
      if (f == 2) o.inliers.push_back(ids[6]);
      ASSERT_TRUE(j->Append(o).ok());
    }
  }
  UploadOptions o;
  o.batch_landmarks = 5;  // three batches
  auto r = UploadJournal(channel_, testing::kAircraftToken, journal, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->frames, 3);
  EXPECT_EQ(r->landmarks, 12);
  EXPECT_EQ(r->batches, 3);
  EXPECT_EQ(r->sent, 3);
  EXPECT_EQ(r->already_applied, 0);
  EXPECT_EQ(r->flight_id.rfind("test_flight_1-", 0), 0u) << r->flight_id;
  EXPECT_EQ(db_.Scalar("SELECT sum(queried) || '/' || sum(inliers) || '/' || sum(outliers) "
                       "FROM landmark_stats"),
            "36/13/4");
  EXPECT_EQ(db_.Scalar("SELECT queried || '/' || inliers || '/' || outliers FROM landmark_stats "
                       "WHERE landmark_id = " +
                       std::to_string(ids[4])),
            "3/0/2");
  // NavRank recomputed by the server as eq. 80 says: every-time inliers rank top, outliers 0.
  EXPECT_GT(r->navrank_updated, 0u);
  EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(ids[0])),
            "255");
  EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(ids[4])), "0");
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmark_stats WHERE dirty"), "0");

  // Again: everything was acknowledged, nothing is sent.
  auto again = UploadJournal(channel_, testing::kAircraftToken, journal, o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->sent, 0);
  EXPECT_EQ(again->skipped, 3);
  // Without the acknowledgement file (another machine, say): sent, acknowledged as already
  // applied, and the counts do not move.
  std::filesystem::remove(journal + ".uploaded");
  auto other = UploadJournal(channel_, testing::kAircraftToken, journal, o);
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other->already_applied, 3);
  EXPECT_EQ(db_.Scalar("SELECT sum(queried) FROM landmark_stats"), "36");
}

TEST_F(UploadTest, AnInterruptedUploadResumes) {
  const auto ids = Ids(10);
  const std::string journal = dir_.Path("j");
  {
    auto j = FlightJournal::Open(journal, "resume");
    ASSERT_TRUE(j.ok());
    FrameObservations o;
    o.queried = ids;
    o.inliers = {ids[0]};
    ASSERT_TRUE(j->Append(o).ok());
  }
  UploadOptions o;
  o.batch_landmarks = 4;  // three batches
  o.retry_seconds = 0;    // one attempt
  // The link goes down after the first batch.
  int calls = 0;
  o.progress = [&](int64_t, int64_t) {
    if (++calls == 1) StopServer();
  };
  auto cut = UploadJournal(channel_, testing::kAircraftToken, journal, o);
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.status().message().find("run the upload again"), std::string::npos)
      << cut.status().ToString();
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmark_stats"), "4");
  // Link back: the upload continues with batch 1.
  StartServer();
  o.progress = nullptr;
  auto rest = UploadJournal(NewChannel(), testing::kAircraftToken, journal, o);
  ASSERT_TRUE(rest.ok()) << rest.status().ToString();
  EXPECT_EQ(rest->skipped, 1);
  EXPECT_EQ(rest->sent, 2);
  EXPECT_EQ(db_.Scalar("SELECT count(*) || '/' || sum(queried) FROM landmark_stats"), "10/10");
}

}  // namespace
}  // namespace navmark::client::recorder
