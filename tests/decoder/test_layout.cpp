#include <gtest/gtest.h>

#include "furrow/common/error.hpp"
#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/frame_encoder.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "support/doc_blocks.hpp"
#include "support/temp_dir.hpp"

#include <fstream>

using namespace furrow::decoder;
using furrow::testing::doc_block;
using nlohmann::json;

namespace {
std::string error_of(const json& j) {
  try {
    FrameLayout::from_json(j, "test.json");
  } catch (const furrow::Error& e) {
    return e.what();
  }
  return "";
}
json default_json() { return json::parse(FrameLayout::builtin_default_json()); }
}  // namespace

TEST(FrameLayout, BuiltInDefaultIsTheDocumentedFrame) {
  const auto& L = FrameLayout::builtin_default();
  EXPECT_EQ(L.frame_length, 23u);
  EXPECT_EQ(L.sync, (std::vector<std::uint8_t>{0xAA, 0x55}));
  ASSERT_TRUE(L.frame_type.has_value());
  EXPECT_EQ(L.frame_type->offset, 2);
  EXPECT_EQ(L.sample_type_value, 1u);
  EXPECT_EQ(L.sequence.offset, 3);
  EXPECT_EQ(L.sequence_bits, 16u);
  EXPECT_EQ(L.clock.offset, 5);
  EXPECT_EQ(L.clock_bits, 32u);
  ASSERT_EQ(L.channels.size(), 3u);
  EXPECT_EQ(L.channels[0].offset, 9);
  EXPECT_EQ(L.channels[2].offset, 17);
  EXPECT_EQ(L.crc, CrcKind::crc16_modbus);
  EXPECT_EQ(L.crc_first, 2);
  EXPECT_EQ(L.crc_last, 20);
  EXPECT_EQ(L.crc_offset, 21);
}

TEST(FrameLayout, DocumentedFrameBytesDecode) {
  const std::string hex = doc_block("docs/wire-format.md", "frame-example");
  std::vector<std::uint8_t> bytes;
  for (std::size_t i = 0; i + 1 < hex.size();) {
    if (hex[i] == ' ' || hex[i] == '\n') { ++i; continue; }
    bytes.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  ASSERT_EQ(bytes.size(), 23u);
  FrameDecoder dec(FrameLayout::builtin_default());
  std::vector<Frame> out;
  dec.feed(bytes, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].counts[0], 1200);
  EXPECT_EQ(out[0].counts[1], -800);
  EXPECT_EQ(out[0].counts[2], 350);
  EXPECT_EQ(dec.counters().crc_failures, 0u);
}

TEST(FrameLayout, DocumentedSecondLayoutRoundTrips) {
  // Big-endian, i24 channels, 12-bit sequence, CCITT-FALSE CRC: described only in JSON.
  const auto L = FrameLayout::from_json(json::parse(doc_block("docs/wire-format.md", "layout-example")), "doc");
  EXPECT_EQ(L.frame_length, 20u);
  EXPECT_EQ(L.crc, CrcKind::crc16_ccitt_false);
  EXPECT_TRUE(L.channels[1].big_endian);
  std::vector<std::uint8_t> bytes;
  const std::vector<std::vector<double>> counts = {{-8388608, 8388607, -1}, {123456, -654321, 0}};
  for (std::uint64_t i = 0; i < 5000; ++i)  // wraps the 12-bit counter once
    encode_frame(L, {0, i, i * 100, counts[i % 2]}, bytes);
  FrameDecoder dec(L);
  std::vector<Frame> out;
  dec.feed(bytes, out);
  ASSERT_EQ(out.size(), 5000u);
  EXPECT_EQ(dec.counters().frames_lost, 0u);
  EXPECT_EQ(dec.counters().crc_failures, 0u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_EQ(out[i].seq, i);
    ASSERT_EQ(out[i].clock_us, static_cast<std::int64_t>(i) * 100 * 100);  // 100 ticks x 100 us
    for (int k = 0; k < 3; ++k) ASSERT_EQ(out[i].counts[static_cast<std::size_t>(k)], counts[i % 2][static_cast<std::size_t>(k)]);
  }
}

TEST(FrameLayout, JsonRoundTrip) {
  const auto& L = FrameLayout::builtin_default();
  const auto again = FrameLayout::from_json(L.to_json(), "round trip");
  EXPECT_EQ(again.to_json(), L.to_json());
}

TEST(FrameLayout, FieldPastFrameEndNamesField) {
  auto j = default_json();
  j["fields"][5]["offset"] = 20;
  const auto e = error_of(j);
  EXPECT_NE(e.find("test.json.fields[5]"), std::string::npos) << e;
  EXPECT_NE(e.find("right_pin"), std::string::npos) << e;
  EXPECT_NE(e.find("past the frame end"), std::string::npos) << e;
}

TEST(FrameLayout, UnknownTypeNamesField) {
  auto j = default_json();
  j["fields"][3]["type"] = "i64";
  const auto e = error_of(j);
  EXPECT_NE(e.find("fields[3]"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown type 'i64'"), std::string::npos) << e;
}

TEST(FrameLayout, CrcRangeOutOfBounds) {
  auto j = default_json();
  j["crc"]["last"] = 30;
  EXPECT_NE(error_of(j).find("crc: field 'last'"), std::string::npos) << error_of(j);
  j = default_json();
  j["crc"]["offset"] = 19;
  EXPECT_NE(error_of(j).find("cannot cover its own bytes"), std::string::npos) << error_of(j);
  j = default_json();
  j["crc"]["offset"] = 22;
  EXPECT_NE(error_of(j).find("past the frame end"), std::string::npos) << error_of(j);
}

TEST(FrameLayout, ContradictionsAreErrors) {
  auto j = default_json();
  j["fields"].erase(1);  // no sequence
  EXPECT_NE(error_of(j).find("no field with role 'sequence'"), std::string::npos);
  j = default_json();
  j["fields"][4]["channel"] = 0;  // channel twice
  EXPECT_NE(error_of(j).find("given twice"), std::string::npos);
  j = default_json();
  j["fields"][5]["channel"] = 5;  // hole
  EXPECT_NE(error_of(j).find("without holes"), std::string::npos);
  j = default_json();
  j["fields"][1]["offset"] = 1;  // on the sync
  EXPECT_NE(error_of(j).find("overlaps the sync"), std::string::npos);
  j = default_json();
  j["fram_length"] = 23;  // misspelt key
  EXPECT_NE(error_of(j).find("unknown key 'fram_length'"), std::string::npos);
  j = default_json();
  j["sync"] = "AZ";
  EXPECT_NE(error_of(j).find("not a hex digit"), std::string::npos);
  j = default_json();
  j["fields"][1]["width_bits"] = 17;
  EXPECT_NE(error_of(j).find("width_bits"), std::string::npos);
}

TEST(FrameLayout, MissingFileNamesIt) {
  try {
    FrameLayout::load("/nonexistent/layout.json");
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/layout.json"), std::string::npos);
  }
}

TEST(FrameLayout, OverlappingFieldsAndACrcOnAFieldAreErrors) {
  auto j = default_json();
  j["fields"][2]["offset"] = 4;  // the clock onto the sequence's second byte
  const auto e = error_of(j);
  EXPECT_NE(e.find("overlaps fields[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("test.json.fields[2]"), std::string::npos) << e;
  j = default_json();
  j["crc"]["offset"] = 18;  // on the last channel
  j["crc"]["last"] = 17;
  EXPECT_NE(error_of(j).find("the CRC (bytes 18..19) lies on fields["), std::string::npos) << error_of(j);
  j = default_json();
  j["crc"]["offset"] = 0;
  j["crc"]["first"] = 2;
  EXPECT_NE(error_of(j).find("offset"), std::string::npos) << error_of(j);
}

TEST(FrameLayout, AbsurdNumbersAreErrors) {
  auto j = default_json();
  for (auto& f : j["fields"])
    if (f["role"] == "clock") f["tick_us"] = 1e300;
  EXPECT_NE(error_of(j).find("tick_us"), std::string::npos);
  j = default_json();
  for (auto& f : j["fields"])
    if (f["role"] == "frame_type") f["sample_value"] = 300;  // a u8 field
  EXPECT_NE(error_of(j).find("sample_value"), std::string::npos) << error_of(j);
  j = default_json();
  j["frame_length"] = 18446744073709551615ull;
  EXPECT_NE(error_of(j).find("frame_length"), std::string::npos) << error_of(j);
}

TEST(FrameLayout, DeeplyNestedFileIsRefusedNotACrash) {
  furrow::testing::TempDir dir;
  const std::string path = dir.file("deep.json");
  {
    std::ofstream f(path);
    f << std::string(200000, '[') << std::string(200000, ']');
  }
  try {
    FrameLayout::load(path);
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": invalid JSON: nested deeper than 64 levels"), std::string::npos) << e.what();
  }
}
