#pragma once
// CRC-16 in the Rocksoft parameter model, computed slicing-by-4 so that one frame's check
// is a handful of independent table loads rather than one long dependency chain per byte.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace furrow::decoder {

enum class CrcKind : std::uint8_t { none, crc16_modbus, crc16_ccitt_false };

struct Crc16Params {
  std::uint16_t poly;     // normal (unreflected) form
  std::uint16_t init;
  bool reflected;         // refin == refout for both CRCs we support
  std::uint16_t xorout;
};

class Crc16 {
 public:
  explicit Crc16(Crc16Params p);
  static const Crc16& for_kind(CrcKind kind);  // kind != none

  std::uint16_t compute(const std::uint8_t* data, std::size_t n) const {
    std::uint16_t crc = p_.init;
    std::size_t i = 0;
    if (p_.reflected) {
      for (; i + 4 <= n; i += 4) {
        const std::uint16_t x = crc ^ static_cast<std::uint16_t>(data[i] | (data[i + 1] << 8));
        crc = t_[3][x & 0xFF] ^ t_[2][x >> 8] ^ t_[1][data[i + 2]] ^ t_[0][data[i + 3]];
      }
      for (; i < n; ++i) crc = static_cast<std::uint16_t>((crc >> 8) ^ t_[0][(crc ^ data[i]) & 0xFF]);
    } else {
      for (; i + 4 <= n; i += 4) {
        const std::uint16_t x = crc ^ static_cast<std::uint16_t>((data[i] << 8) | data[i + 1]);
        crc = t_[3][x >> 8] ^ t_[2][x & 0xFF] ^ t_[1][data[i + 2]] ^ t_[0][data[i + 3]];
      }
      for (; i < n; ++i)
        crc = static_cast<std::uint16_t>((crc << 8) ^ t_[0][((crc >> 8) ^ data[i]) & 0xFF]);
    }
    return crc ^ p_.xorout;
  }

 private:
  Crc16Params p_;
  std::array<std::array<std::uint16_t, 256>, 4> t_{};
};

CrcKind crc_kind_from_name(const std::string& name);  // throws std::invalid_argument
const char* crc_kind_name(CrcKind kind);

}  // namespace furrow::decoder
