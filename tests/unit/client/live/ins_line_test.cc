#include "client/live/ins_line.h"

#include <gtest/gtest.h>

namespace navmark::client::live {
namespace {

TimedIns ASample() {
  TimedIns t;
  t.time_s = 12.5;
  InsSample& s = t.ins;
  s.lat_deg = -8.05123456789;
  s.lon_deg = -34.9;
  s.height_m = 1500.25;
  s.roll_deg = 0.1;
  s.pitch_deg = -0.2;
  s.yaw_deg = 271.5;
  s.var_n_m2 = 100;
  s.var_e_m2 = 121;
  s.var_d_m2 = 9;
  s.cov_ne_m2 = -3;
  s.sigma_roll_deg = s.sigma_pitch_deg = 0.1;
  s.sigma_yaw_deg = 0.2;
  s.dvar_n_m2 = 0.5;
  s.dvar_e_m2 = 0.5;
  s.dvar_d_m2 = 0.01;
  return t;
}

TEST(InsLine, FormatParsesBackExactly) {
  const TimedIns t = ASample();
  auto back = ParseInsLine(FormatInsLine(t) + "\r\n");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->time_s, t.time_s);
  EXPECT_EQ(back->ins.lat_deg, t.ins.lat_deg);
  EXPECT_EQ(back->ins.yaw_deg, t.ins.yaw_deg);
  EXPECT_EQ(back->ins.cov_ne_m2, t.ins.cov_ne_m2);
  EXPECT_EQ(back->ins.dvar_d_m2, t.ins.dvar_d_m2);
}

TEST(InsLine, RefusesWhatIsNotASampleAndSaysWhy) {
  const std::string good = FormatInsLine(ASample());
  struct Case {
    std::string line, says;
  } cases[] = {
      {"gps,1,2", "does not start with"},
      {good.substr(0, good.rfind(',')), "has 16 numbers, not 17"},
      {"ins,nan" + good.substr(good.find(',', 4)), "time_s 'nan' is not a finite number"},
      {"ins,1,91" + good.substr(good.find(',', good.find(',', 4) + 1)), "not a latitude"},
      {"ins,1,abc" + good.substr(good.find(',', good.find(',', 4) + 1)), "lat_deg 'abc'"},
  };
  for (const auto& c : cases) {
    auto r = ParseInsLine(c.line);
    ASSERT_FALSE(r.ok()) << c.line;
    EXPECT_NE(r.status().message().find(c.says), std::string::npos) << r.status().message();
  }
  TimedIns neg = ASample();
  neg.ins.var_e_m2 = -1;
  auto r = ParseInsLine(FormatInsLine(neg));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("var_e_m2 is negative"), std::string::npos);
  TimedIns notcov = ASample();
  notcov.ins.cov_ne_m2 = 200;
  EXPECT_FALSE(ParseInsLine(FormatInsLine(notcov)).ok());
}

}  // namespace
}  // namespace navmark::client::live
