#pragma once
// The collector's frame described as data: sync bytes, length, fields with their roles, CRC.
// A layout is read from JSON (docs/wire-format.md) and checked once, so the decoder's hot
// path never has to ask whether a field fits in the frame.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/crc.hpp"

namespace furrow::decoder {

inline constexpr std::size_t kMaxChannels = 8;

enum class FieldType : std::uint8_t { u8, u16, u32, i16, i24, i32, f32 };

std::size_t field_size(FieldType t);
const char* field_type_name(FieldType t);

struct FieldSpec {
  std::string name;
  std::uint16_t offset = 0;
  FieldType type = FieldType::u8;
  bool big_endian = false;
};

struct FrameLayout {
  std::string name;
  std::vector<std::uint8_t> sync;
  std::size_t frame_length = 0;

  std::optional<FieldSpec> frame_type;  // absent: every frame is a sample
  std::uint32_t sample_type_value = 0;
  // Which other frame types are numbered by the samples' sequence counter. Absent: the decoder
  // tells from the numbers themselves (a type whose frames continue the samples' counter shares
  // it); given: exactly these do, and every other type is numbered apart.
  std::optional<std::vector<std::uint32_t>> sequence_shared_by;

  FieldSpec sequence;
  unsigned sequence_bits = 16;

  FieldSpec clock;
  unsigned clock_bits = 32;
  double clock_tick_us = 1.0;

  std::vector<FieldSpec> channels;  // load channels, in channel order

  CrcKind crc = CrcKind::none;
  std::uint16_t crc_first = 0;  // first byte covered
  std::uint16_t crc_last = 0;   // last byte covered (inclusive)
  std::uint16_t crc_offset = 0;
  bool crc_big_endian = false;

  // Parses and validates; `where` names the source in errors (a file name, "built-in").
  static FrameLayout from_json(const nlohmann::json& j, const std::string& where);
  static FrameLayout load(const std::filesystem::path& path);
  // The collector's default 23-byte frame, from the layout file compiled into the binary.
  static const FrameLayout& builtin_default();
  static const std::string& builtin_default_json();

  nlohmann::json to_json() const;
};

// Reads a field's raw value. Integer types come back exact; f32 as its float value.
double read_field_value(const FieldSpec& f, const std::uint8_t* frame);
std::uint64_t read_field_unsigned(const FieldSpec& f, const std::uint8_t* frame);

}  // namespace furrow::decoder
