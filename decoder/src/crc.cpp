#include "furrow/decoder/crc.hpp"

#include <stdexcept>

namespace furrow::decoder {
namespace {
std::uint16_t reflect16(std::uint16_t v) {
  std::uint16_t r = 0;
  for (int i = 0; i < 16; ++i)
    if (v & (1u << i)) r = static_cast<std::uint16_t>(r | (1u << (15 - i)));
  return r;
}
}  // namespace

Crc16::Crc16(Crc16Params p) : p_(p) {
  if (p_.reflected) {
    const std::uint16_t rpoly = reflect16(p_.poly);
    for (unsigned b = 0; b < 256; ++b) {
      std::uint16_t c = static_cast<std::uint16_t>(b);
      for (int k = 0; k < 8; ++k) c = static_cast<std::uint16_t>((c & 1) ? (c >> 1) ^ rpoly : c >> 1);
      t_[0][b] = c;
    }
    // t_[k][b]: byte b followed by k zero bytes.
    for (int k = 1; k < 4; ++k)
      for (unsigned b = 0; b < 256; ++b)
        t_[k][b] = static_cast<std::uint16_t>((t_[k - 1][b] >> 8) ^ t_[0][t_[k - 1][b] & 0xFF]);
  } else {
    for (unsigned b = 0; b < 256; ++b) {
      std::uint16_t c = static_cast<std::uint16_t>(b << 8);
      for (int k = 0; k < 8; ++k)
        c = static_cast<std::uint16_t>((c & 0x8000) ? (c << 1) ^ p_.poly : c << 1);
      t_[0][b] = c;
    }
    for (int k = 1; k < 4; ++k)
      for (unsigned b = 0; b < 256; ++b)
        t_[k][b] = static_cast<std::uint16_t>((t_[k - 1][b] << 8) ^ t_[0][t_[k - 1][b] >> 8]);
  }
}

const Crc16& Crc16::for_kind(CrcKind kind) {
  static const Crc16 modbus({0x8005, 0xFFFF, true, 0x0000});
  static const Crc16 ccitt_false({0x1021, 0xFFFF, false, 0x0000});
  switch (kind) {
    case CrcKind::crc16_modbus: return modbus;
    case CrcKind::crc16_ccitt_false: return ccitt_false;
    case CrcKind::none: break;
  }
  throw std::invalid_argument("no CRC table for kind 'none'");
}

CrcKind crc_kind_from_name(const std::string& name) {
  if (name == "none") return CrcKind::none;
  if (name == "crc16-modbus") return CrcKind::crc16_modbus;
  if (name == "crc16-ccitt-false") return CrcKind::crc16_ccitt_false;
  throw std::invalid_argument("unknown CRC '" + name + "' (expected crc16-modbus, crc16-ccitt-false or none)");
}

const char* crc_kind_name(CrcKind kind) {
  switch (kind) {
    case CrcKind::none: return "none";
    case CrcKind::crc16_modbus: return "crc16-modbus";
    case CrcKind::crc16_ccitt_false: return "crc16-ccitt-false";
  }
  return "?";
}

}  // namespace furrow::decoder
