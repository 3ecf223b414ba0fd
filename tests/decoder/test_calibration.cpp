#include <gtest/gtest.h>

#include "furrow/common/error.hpp"
#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/sample.hpp"
#include "support/doc_blocks.hpp"

using namespace furrow::decoder;
using nlohmann::json;

TEST(Calibration, DocumentedExampleIsTheBuiltInDefault) {
  const auto doc = Calibration::from_json(json::parse(furrow::testing::doc_block("docs/hitch.md", "calibration-example")), "doc");
  const auto& def = Calibration::builtin_default();
  ASSERT_EQ(doc.channels.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(doc.channels[i].newtons_per_count, def.channels[i].newtons_per_count);
    EXPECT_DOUBLE_EQ(doc.channels[i].zero_counts, def.channels[i].zero_counts);
  }
  EXPECT_EQ(doc.tare.mode, TareMode::window);
}

TEST(Calibration, TwoPointGivesSlopeAndZero) {
  // 1000 counts at 0 N and 41000 counts at 10 kN: 0.25 N/count, zero at 1000 counts.
  const auto c = Calibration::from_json(json::parse(R"({"channels":[{"two_point":{"counts_a":1000,"newtons_a":0,"counts_b":41000,"newtons_b":10000}}]})"), "t");
  EXPECT_DOUBLE_EQ(c.channels[0].newtons_per_count, 0.25);
  EXPECT_DOUBLE_EQ(c.channels[0].zero_counts, 1000);
  EXPECT_DOUBLE_EQ(c.channels[0].newtons(21000, c.channels[0].zero_counts), 5000);
  // Two points not through zero load: 2000 counts at 500 N, 6000 counts at 1500 N.
  const auto d = Calibration::from_json(json::parse(R"({"channels":[{"two_point":{"counts_a":2000,"newtons_a":500,"counts_b":6000,"newtons_b":1500}}]})"), "t");
  EXPECT_DOUBLE_EQ(d.channels[0].newtons_per_count, 0.25);
  EXPECT_DOUBLE_EQ(d.channels[0].zero_counts, 0);
}

TEST(Calibration, ErrorsNameFileAndField) {
  auto msg = [](const char* text) {
    try {
      Calibration::from_json(json::parse(text), "cal.json");
    } catch (const furrow::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg(R"({"channels":[{"name":"a"}]})").find("cal.json.channels[0]"), std::string::npos);
  EXPECT_NE(msg(R"({"channels":[{"newtons_per_count":1,"two_point":{}}]})").find("not both"), std::string::npos);
  EXPECT_NE(msg(R"({"channels":[{"newtons_per_count":1}],"tare":{"mode":"window"}})").find("window_s"), std::string::npos);
  EXPECT_NE(msg(R"({"channels":[{"newtons_per_count":1}],"tare":{"mode":"explicit","zero_counts":[1,2]}})").find("zero_counts"), std::string::npos);
  EXPECT_NE(msg(R"({"channels":[{"two_point":{"counts_a":5,"newtons_a":0,"counts_b":5,"newtons_b":9}}]})").find("counts_b"), std::string::npos);
}

TEST(Calibration, MissingChannelAgainstLayout) {
  const auto c = Calibration::from_json(json::parse(R"({"channels":[{"newtons_per_count":1},{"newtons_per_count":1}]})"), "two.json");
  try {
    c.check_channel_count(3, "two.json");
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("two.json: field 'channels'"), std::string::npos) << e.what();
  }
}

TEST(SampleBuilder, TareWindowReMeasuresZeroAndHoldsSamplesBack) {
  auto cal = Calibration::from_json(json::parse(R"({"channels":[
      {"newtons_per_count":2,"zero_counts":0},{"newtons_per_count":1,"zero_counts":0},{"newtons_per_count":1,"zero_counts":0}],
      "tare":{"mode":"window","window_s":0.045}})"), "t");
  HitchLinks straight{{1, 0, 0}, {1, 0, 0}, {1, 0, 0}};  // all links along x: draft = sum
  SampleBuilder b(cal, straight);
  std::vector<Sample> out;
  for (int i = 0; i < 10; ++i) {
    Frame f;
    f.seq = static_cast<std::uint64_t>(i);
    f.clock_us = 1'000'000 + i * 10000;
    f.n_channels = 3;
    // Lifted (first 5 samples, 0..40 ms): counts 100/200/300. Then a load of 50 counts more.
    const double load = i < 5 ? 0 : 50;
    f.counts = {100 + load, 200 + load, 300 + load};
    b.push(f, out);
    if (i < 4) {
      EXPECT_TRUE(out.empty()) << "held back during the tare window";
    }
  }
  b.finish(out);
  ASSERT_EQ(out.size(), 10u);
  EXPECT_EQ(b.zero_counts()[0], 100);
  EXPECT_EQ(b.zero_counts()[2], 300);
  EXPECT_DOUBLE_EQ(out[0].draft_n, 0.0);
  EXPECT_DOUBLE_EQ(out[9].force_n[0], 100.0);  // 50 counts x 2 N/count
  EXPECT_DOUBLE_EQ(out[9].draft_n, 200.0);
  EXPECT_DOUBLE_EQ(out[9].t_s, 0.09);
}
