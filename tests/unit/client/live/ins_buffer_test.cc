#include "client/live/ins_buffer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

namespace navmark::client::live {
namespace {

TimedIns At(double t, double lat, double yaw, double dvar) {
  TimedIns s;
  s.time_s = t;
  s.ins.lat_deg = lat;
  s.ins.lon_deg = 10;
  s.ins.yaw_deg = yaw;
  s.ins.var_n_m2 = s.ins.var_e_m2 = 100 * t;
  s.ins.dvar_n_m2 = s.ins.dvar_e_m2 = dvar;
  return s;
}

TEST(InsBuffer, ASampleAtTheFramesTimeIsTakenAsItCame) {
  InsBuffer b;
  ASSERT_TRUE(b.Push(At(1, 45.0, 10, 0), 0).ok());
  ASSERT_TRUE(b.Push(At(2, 45.1, 20, 4), 0).ok());
  auto s = b.At(2, 1, 0, 1);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->lat_deg, 45.1);
  EXPECT_EQ(s->dvar_n_m2, 4);  // what the position gained since the frame at t=1
}

TEST(InsBuffer, BetweenSamplesItInterpolatesTheShortWayRound) {
  InsBuffer b;
  ASSERT_TRUE(b.Push(At(0, 45.0, 350, 0), 0).ok());
  ASSERT_TRUE(b.Push(At(1, 45.2, 10, 2), 0).ok());
  ASSERT_TRUE(b.Push(At(2, 45.4, 30, 2), 0).ok());
  auto s = b.At(1.5, 0.5, 0, 1);
  ASSERT_TRUE(s.ok());
  EXPECT_NEAR(s->lat_deg, 45.3, 1e-12);
  EXPECT_NEAR(s->yaw_deg, 20, 1e-12);
  auto w = b.At(0.5, NAN, 0, 1);
  ASSERT_TRUE(w.ok());
  EXPECT_NEAR(w->yaw_deg, 0, 1e-12);  // 350 -> 10 through north, not through 180
  EXPECT_EQ(w->dvar_n_m2, 0);         // the first frame: nothing before it
  // Half of each second's growth: from 0.5 to 1.5 s it gained 1 + 1.
  EXPECT_NEAR(s->dvar_n_m2, 2, 1e-12);
}

TEST(InsBuffer, RefusesSamplesOutOfOrderAndCountsThem) {
  InsBuffer b;
  ASSERT_TRUE(b.Push(At(2, 45, 0, 0), 0).ok());
  EXPECT_FALSE(b.Push(At(1, 45, 0, 0), 0).ok());
  EXPECT_FALSE(b.Push(At(2, 45, 0, 0), 0).ok());
  EXPECT_FALSE(b.PushLine("ins,garbage", 0).ok());
  EXPECT_EQ(b.received(), 1);
  EXPECT_EQ(b.refused(), 3);
  EXPECT_NE(b.last_refusal().find("ins,garbage"), std::string::npos);
}

TEST(InsBuffer, WaitsForTheSampleAFrameNeedsThenHoldsTheNewestOnlyNearIt) {
  InsBuffer b;
  ASSERT_TRUE(b.Push(At(1, 45, 0, 0), 0).ok());
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    (void)b.Push(At(2, 46, 0, 0), 0);
  });
  auto s = b.At(2, 1, 2.0, 0.5);  // waits for the sample at t=2
  late.join();
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->lat_deg, 46);
  // No sample after t=2.3: the newest (t=2) is held, 0.3 s old; at t=5 it is too old.
  auto held = b.At(2.3, 2, 0, 0.5);
  ASSERT_TRUE(held.ok());
  EXPECT_EQ(held->lat_deg, 46);
  auto none = b.At(5, 2, 0, 0.5);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no INS sample within"), std::string::npos);
}

TEST(InsBuffer, KeepsOnlyItsWindow) {
  InsBuffer b(10);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(b.Push(At(i, 45, 0, 0), 0).ok());
  EXPECT_FALSE(b.At(500, NAN, 0, 1).ok());  // long gone
  EXPECT_TRUE(b.At(995, NAN, 0, 1).ok());
}

}  // namespace
}  // namespace navmark::client::live
