#include <gtest/gtest.h>

#include <random>
#include <string>

#include "furrow/decoder/crc.hpp"

using namespace furrow::decoder;

namespace {
// Bit-at-a-time reference, independent of the table code.
std::uint16_t reference_crc(const std::uint8_t* d, std::size_t n, bool reflected, std::uint16_t poly) {
  std::uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    if (reflected) {
      c ^= d[i];
      for (int k = 0; k < 8; ++k) c = (c & 1) ? static_cast<std::uint16_t>((c >> 1) ^ 0xA001) : static_cast<std::uint16_t>(c >> 1);
    } else {
      c ^= static_cast<std::uint16_t>(d[i] << 8);
      for (int k = 0; k < 8; ++k) c = (c & 0x8000) ? static_cast<std::uint16_t>((c << 1) ^ poly) : static_cast<std::uint16_t>(c << 1);
    }
  }
  return c;
}
}  // namespace

TEST(Crc16, CatalogueCheckValues) {
  const std::string s = "123456789";
  const auto* d = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(Crc16::for_kind(CrcKind::crc16_modbus).compute(d, s.size()), 0x4B37);
  EXPECT_EQ(Crc16::for_kind(CrcKind::crc16_ccitt_false).compute(d, s.size()), 0x29B1);
}

TEST(Crc16, SlicingMatchesBitwiseForEveryLength) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> buf(64);
  for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
  for (std::size_t n = 0; n <= buf.size(); ++n) {
    EXPECT_EQ(Crc16::for_kind(CrcKind::crc16_modbus).compute(buf.data(), n), reference_crc(buf.data(), n, true, 0))
        << "length " << n;
    EXPECT_EQ(Crc16::for_kind(CrcKind::crc16_ccitt_false).compute(buf.data(), n),
              reference_crc(buf.data(), n, false, 0x1021))
        << "length " << n;
  }
}

TEST(Crc16, Names) {
  EXPECT_EQ(crc_kind_from_name("crc16-modbus"), CrcKind::crc16_modbus);
  EXPECT_EQ(crc_kind_from_name("none"), CrcKind::none);
  EXPECT_THROW(crc_kind_from_name("crc32"), std::invalid_argument);
}
