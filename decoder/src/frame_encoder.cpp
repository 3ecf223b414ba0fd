#include "furrow/decoder/frame_encoder.hpp"

#include <cmath>
#include <cstring>

namespace furrow::decoder {
namespace {
void put(const FieldSpec& f, std::uint64_t u, std::uint8_t* frame) {
  const std::size_t n = field_size(f.type);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t byte = static_cast<std::uint8_t>(u >> (8 * i));
    frame[f.offset + (f.big_endian ? n - 1 - i : i)] = byte;
  }
}
void put_value(const FieldSpec& f, double v, std::uint8_t* frame) {
  if (f.type == FieldType::f32) {
    const float x = static_cast<float>(v);
    std::uint32_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    put(f, bits, frame);
    return;
  }
  const auto i = static_cast<std::int64_t>(std::llround(v));
  put(f, static_cast<std::uint64_t>(i), frame);
}
}  // namespace

void encode_frame(const FrameLayout& L, const FrameValues& v, std::vector<std::uint8_t>& out) {
  const std::size_t base = out.size();
  out.resize(base + L.frame_length, 0);
  std::uint8_t* f = out.data() + base;
  std::memcpy(f, L.sync.data(), L.sync.size());
  if (L.frame_type) put(*L.frame_type, v.frame_type, f);
  const std::uint64_t smask = L.sequence_bits >= 64 ? ~0ull : (1ull << L.sequence_bits) - 1;
  const std::uint64_t cmask = L.clock_bits >= 64 ? ~0ull : (1ull << L.clock_bits) - 1;
  put(L.sequence, v.seq & smask, f);
  put(L.clock, v.clock_ticks & cmask, f);
  for (std::size_t i = 0; i < L.channels.size() && i < v.counts.size(); ++i) put_value(L.channels[i], v.counts[i], f);
  if (L.crc != CrcKind::none) {
    const std::uint16_t c = Crc16::for_kind(L.crc).compute(f + L.crc_first, std::size_t{L.crc_last} - L.crc_first + 1u);
    if (L.crc_big_endian) {
      f[L.crc_offset] = static_cast<std::uint8_t>(c >> 8);
      f[L.crc_offset + 1] = static_cast<std::uint8_t>(c & 0xFF);
    } else {
      f[L.crc_offset] = static_cast<std::uint8_t>(c & 0xFF);
      f[L.crc_offset + 1] = static_cast<std::uint8_t>(c >> 8);
    }
  }
}

}  // namespace furrow::decoder
