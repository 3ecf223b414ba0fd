#include "furrow/decoder/frame_layout.hpp"

#include <cstring>
#include <set>

#include "furrow/common/json_file.hpp"

namespace furrow::decoder {

std::size_t field_size(FieldType t) {
  switch (t) {
    case FieldType::u8: return 1;
    case FieldType::u16: case FieldType::i16: return 2;
    case FieldType::i24: return 3;
    case FieldType::u32: case FieldType::i32: case FieldType::f32: return 4;
  }
  return 0;
}

const char* field_type_name(FieldType t) {
  switch (t) {
    case FieldType::u8: return "u8";
    case FieldType::u16: return "u16";
    case FieldType::u32: return "u32";
    case FieldType::i16: return "i16";
    case FieldType::i24: return "i24";
    case FieldType::i32: return "i32";
    case FieldType::f32: return "f32";
  }
  return "?";
}

namespace {

FieldType parse_type(const JsonObject& o) {
  const std::string s = o.string("type");
  static const std::pair<const char*, FieldType> names[] = {
      {"u8", FieldType::u8},   {"u16", FieldType::u16}, {"u32", FieldType::u32},
      {"i16", FieldType::i16}, {"i24", FieldType::i24}, {"i32", FieldType::i32},
      {"f32", FieldType::f32}};
  for (const auto& [n, t] : names)
    if (s == n) return t;
  o.fail("type", "unknown type '" + s + "' (expected u8, u16, u32, i16, i24, i32 or f32)");
}

bool parse_order(const JsonObject& o, const char* key, bool fallback_big) {
  if (!o.has(key)) return fallback_big;
  const std::string s = o.string(key);
  if (s == "little") return false;
  if (s == "big") return true;
  o.fail(key, "expected 'little' or 'big', got '" + s + "'");
}

std::vector<std::uint8_t> parse_sync(const JsonObject& o) {
  const std::string s = o.string("sync");
  std::vector<std::uint8_t> out;
  std::string digits;
  for (char c : s)
    if (c != ' ') digits += c;
  if (digits.empty() || digits.size() % 2 != 0)
    o.fail("sync", "expected hex bytes such as \"AA 55\", got \"" + s + "\"");
  for (std::size_t i = 0; i < digits.size(); i += 2) {
    unsigned v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = digits[i + static_cast<std::size_t>(k)];
      unsigned d;
      if (c >= '0' && c <= '9') d = static_cast<unsigned>(c - '0');
      else if (c >= 'a' && c <= 'f') d = static_cast<unsigned>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') d = static_cast<unsigned>(c - 'A' + 10);
      else o.fail("sync", std::string("'") + c + "' is not a hex digit");
      v = v * 16 + d;
    }
    out.push_back(static_cast<std::uint8_t>(v));
  }
  return out;
}

std::string hex_bytes(const std::vector<std::uint8_t>& b) {
  static const char* digits = "0123456789ABCDEF";
  std::string s;
  for (auto v : b) {
    if (!s.empty()) s += ' ';
    s += digits[v >> 4];
    s += digits[v & 15];
  }
  return s;
}

unsigned parse_width(const JsonObject& o, FieldType t) {
  const unsigned bits = static_cast<unsigned>(field_size(t) * 8);
  const long long w = o.integer_or("width_bits", bits);
  if (w < 2 || w > static_cast<long long>(bits))
    o.fail("width_bits", "must be between 2 and " + std::to_string(bits) + " for type " +
                             field_type_name(t));
  return static_cast<unsigned>(w);
}

// One field's name, type, byte order and place: inside the frame, off the sync bytes, over no
// field before it.
FieldSpec read_field(const JsonObject& f, std::size_t i, const FrameLayout& L, bool default_big,
                     const std::vector<FieldSpec>& all_fields) {
  FieldSpec spec;
  spec.name = f.string_or("name", "field" + std::to_string(i));
  spec.type = parse_type(f);
  spec.big_endian = parse_order(f, "byte_order", default_big);
  const long long off = f.integer("offset");
  if (off < 0 || static_cast<std::size_t>(off) + field_size(spec.type) > L.frame_length)
    f.fail("offset", "field '" + spec.name + "' (" + field_type_name(spec.type) + " at " +
                         std::to_string(off) + ") runs past the frame end (" +
                         std::to_string(L.frame_length) + " bytes)");
  if (static_cast<std::size_t>(off) < L.sync.size())
    f.fail("offset", "field '" + spec.name + "' overlaps the sync bytes");
  spec.offset = static_cast<std::uint16_t>(off);
  for (std::size_t k = 0; k < all_fields.size(); ++k) {
    const auto& o = all_fields[k];
    if (spec.offset < o.offset + field_size(o.type) && o.offset < spec.offset + field_size(spec.type))
      f.fail("offset", "field '" + spec.name + "' (bytes " + std::to_string(spec.offset) + ".." +
                           std::to_string(spec.offset + field_size(spec.type) - 1) + ") overlaps fields[" +
                           std::to_string(k) + "] '" + o.name + "' (bytes " + std::to_string(o.offset) + ".." +
                           std::to_string(o.offset + field_size(o.type) - 1) + ")");
  }
  return spec;
}

// What the file's fields have given so far, for the checks that span fields.
struct FieldRoles {
  bool have_seq = false, have_clock = false;
  std::set<long long> channel_ids;
  std::vector<std::pair<long long, FieldSpec>> channels;
};

// A field's role: the frame type (with the types that share the sequence), the sequence
// counter, the collector's clock, or a load channel.
void take_role(const JsonObject& f, const FieldSpec& spec, FrameLayout& L, FieldRoles& roles) {
  auto& have_seq = roles.have_seq;
  auto& have_clock = roles.have_clock;
  auto& channel_ids = roles.channel_ids;
  auto& channels = roles.channels;
  const std::string role = f.string("role");
  auto need_integer = [&] {
    if (spec.type == FieldType::f32) f.fail("type", "a " + role + " field must be an integer type");
  };
  if (role == "frame_type") {
    if (L.frame_type) f.fail("role", "a second frame_type field");
    need_integer();
    L.frame_type = spec;
    const long long type_max = (1ll << (8 * field_size(spec.type))) - 1;
    L.sample_type_value = static_cast<std::uint32_t>(f.integer_in("sample_value", 0, 0, type_max));
    if (!f.has("sample_value")) f.fail("sample_value", "missing");
    if (f.has("sequence_shared_by")) {
      const auto& a = f.array("sequence_shared_by");
      std::vector<std::uint32_t> types;
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (!a[k].is_number_integer() || a[k].get<long long>() < 0 || a[k].get<long long>() > type_max)
          f.fail("sequence_shared_by", "element " + std::to_string(k) + ": expected a frame type value 0.." +
                                           std::to_string(type_max));
        const auto v = static_cast<std::uint32_t>(a[k].get<long long>());
        if (v == L.sample_type_value) f.fail("sequence_shared_by", "lists the sample type itself");
        types.push_back(v);
      }
      L.sequence_shared_by = std::move(types);
    }
  } else if (f.has("sequence_shared_by")) {
    f.fail("sequence_shared_by", "belongs on the field with role 'frame_type'");
  } else if (role == "sequence") {
    if (have_seq) f.fail("role", "a second sequence field");
    need_integer();
    L.sequence = spec;
    L.sequence_bits = parse_width(f, spec.type);
    have_seq = true;
  } else if (role == "clock") {
    if (have_clock) f.fail("role", "a second clock field");
    need_integer();
    L.clock = spec;
    L.clock_bits = parse_width(f, spec.type);
    L.clock_tick_us = f.number_or("tick_us", 1.0);
    // A tick longer than a second is no sample clock; an absurd one would overflow the
    // microsecond time axis (int64) within a few ticks.
    if (!(L.clock_tick_us > 0 && L.clock_tick_us <= 1e6)) f.fail("tick_us", "must be in (0, 1000000] microseconds");
    have_clock = true;
  } else if (role == "load") {
    const long long ch = f.integer("channel");
    if (ch < 0 || ch >= static_cast<long long>(kMaxChannels))
      f.fail("channel", "must be between 0 and " + std::to_string(kMaxChannels - 1));
    if (!channel_ids.insert(ch).second) f.fail("channel", "channel " + std::to_string(ch) + " given twice");
    channels.emplace_back(ch, spec);
  } else {
    f.fail("role", "unknown role '" + role + "' (expected frame_type, sequence, clock or load)");
  }
}

// The CRC's kind and the bytes it covers; where it sits, off every field and the sync.
void read_crc(const JsonObject& root, FrameLayout& L, bool default_big, const std::vector<FieldSpec>& all_fields) {
  const JsonObject crc = root.object("crc");
  crc.only({"kind", "first", "last", "offset", "byte_order"});
  try {
    L.crc = crc_kind_from_name(crc.string("kind"));
  } catch (const std::invalid_argument& e) {
    crc.fail("kind", e.what());
  }
  if (L.crc != CrcKind::none) {
    const long long first = crc.integer("first"), last = crc.integer("last"),
                    off = crc.integer("offset");
    if (first < 0 || first >= static_cast<long long>(L.frame_length))
      crc.fail("first", "outside the frame (0.." + std::to_string(L.frame_length - 1) + ")");
    if (last < first || last >= static_cast<long long>(L.frame_length))
      crc.fail("last", "must be between 'first' and the frame's last byte (" +
                           std::to_string(L.frame_length - 1) + ")");
    if (off < 0 || off + 2 > static_cast<long long>(L.frame_length))
      crc.fail("offset", "the 2-byte CRC runs past the frame end");
    if (off <= last && off + 1 >= first) crc.fail("offset", "the CRC cannot cover its own bytes");
    for (std::size_t k = 0; k < all_fields.size(); ++k) {
      const auto& o = all_fields[k];
      if (off < o.offset + static_cast<long long>(field_size(o.type)) && o.offset < off + 2)
        crc.fail("offset", "the CRC (bytes " + std::to_string(off) + ".." + std::to_string(off + 1) + ") lies on fields[" +
                               std::to_string(k) + "] '" + o.name + "'");
    }
    if (off < static_cast<long long>(L.sync.size())) crc.fail("offset", "the CRC lies on the sync bytes");
    L.crc_first = static_cast<std::uint16_t>(first);
    L.crc_last = static_cast<std::uint16_t>(last);
    L.crc_offset = static_cast<std::uint16_t>(off);
    L.crc_big_endian = parse_order(crc, "byte_order", default_big);
  }
}

}  // namespace

FrameLayout FrameLayout::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject root(j, where);
  root.only({"name", "description", "sync", "frame_length", "byte_order", "fields", "crc"});
  FrameLayout L;
  L.name = root.string_or("name", "unnamed");
  L.sync = parse_sync(root);
  const long long len = root.integer("frame_length");
  if (len < 1 || len > 4096) root.fail("frame_length", "must be between 1 and 4096");
  L.frame_length = static_cast<std::size_t>(len);
  if (L.sync.size() >= L.frame_length) root.fail("sync", "longer than the frame");
  const bool default_big = parse_order(root, "byte_order", false);

  FieldRoles roles;
  std::vector<FieldSpec> all_fields;  // in file order, for the overlap check
  const auto& fields = root.array("fields");
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const JsonObject f = root.element("fields", i);
    f.only({"name", "offset", "type", "byte_order", "role", "width_bits", "tick_us", "channel",
            "sample_value", "sequence_shared_by"});
    const FieldSpec spec = read_field(f, i, L, default_big, all_fields);
    all_fields.push_back(spec);
    take_role(f, spec, L, roles);
  }
  if (!roles.have_seq) root.fail("fields", "no field with role 'sequence'");
  if (!roles.have_clock) root.fail("fields", "no field with role 'clock'");
  if (roles.channels.empty()) root.fail("fields", "no field with role 'load'");
  L.channels.resize(roles.channels.size());
  for (auto& [ch, spec] : roles.channels) {
    if (ch >= static_cast<long long>(roles.channels.size()))
      root.fail("fields", "load channels must be numbered 0.." + std::to_string(roles.channels.size() - 1) +
                              " without holes; found channel " + std::to_string(ch));
    L.channels[static_cast<std::size_t>(ch)] = spec;
  }
  read_crc(root, L, default_big, all_fields);
  return L;
}

FrameLayout FrameLayout::load(const std::filesystem::path& path) {
  return from_json(read_json_file(path), path.string());
}

nlohmann::json FrameLayout::to_json() const {
  using nlohmann::json;
  auto field = [](const FieldSpec& f, const char* role) {
    return json{{"name", f.name}, {"offset", f.offset}, {"type", field_type_name(f.type)},
                {"byte_order", f.big_endian ? "big" : "little"}, {"role", role}};
  };
  json fields = json::array();
  if (frame_type) {
    auto f = field(*frame_type, "frame_type");
    f["sample_value"] = sample_type_value;
    if (sequence_shared_by) f["sequence_shared_by"] = *sequence_shared_by;
    fields.push_back(f);
  }
  auto s = field(sequence, "sequence");
  s["width_bits"] = sequence_bits;
  fields.push_back(s);
  auto c = field(clock, "clock");
  c["width_bits"] = clock_bits;
  c["tick_us"] = clock_tick_us;
  fields.push_back(c);
  for (std::size_t i = 0; i < channels.size(); ++i) {
    auto ch = field(channels[i], "load");
    ch["channel"] = i;
    fields.push_back(ch);
  }
  json crcj{{"kind", crc_kind_name(crc)}};
  if (crc != CrcKind::none) {
    crcj["first"] = crc_first;
    crcj["last"] = crc_last;
    crcj["offset"] = crc_offset;
    crcj["byte_order"] = crc_big_endian ? "big" : "little";
  }
  return json{{"name", name}, {"sync", hex_bytes(sync)}, {"frame_length", frame_length},
              {"fields", fields}, {"crc", crcj}};
}

std::uint64_t read_field_unsigned(const FieldSpec& f, const std::uint8_t* frame) {
  const std::uint8_t* p = frame + f.offset;
  const std::size_t n = field_size(f.type);
  std::uint64_t v = 0;
  if (f.big_endian)
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
  else
    for (std::size_t i = n; i-- > 0;) v = (v << 8) | p[i];
  return v;
}

double read_field_value(const FieldSpec& f, const std::uint8_t* frame) {
  const std::uint64_t u = read_field_unsigned(f, frame);
  switch (f.type) {
    case FieldType::u8: case FieldType::u16: case FieldType::u32: return static_cast<double>(u);
    case FieldType::i16: return static_cast<std::int16_t>(static_cast<std::uint16_t>(u));
    case FieldType::i24: {
      const std::int32_t s = static_cast<std::int32_t>(static_cast<std::uint32_t>(u) << 8) >> 8;
      return s;
    }
    case FieldType::i32: return static_cast<std::int32_t>(static_cast<std::uint32_t>(u));
    case FieldType::f32: {
      const std::uint32_t bits = static_cast<std::uint32_t>(u);
      float x;
      std::memcpy(&x, &bits, sizeof x);
      return x;
    }
  }
  return 0;
}

}  // namespace furrow::decoder
