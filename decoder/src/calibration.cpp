#include "furrow/decoder/calibration.hpp"

#include <cmath>

#include "furrow/common/json_file.hpp"

namespace furrow::decoder {

Calibration Calibration::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject root(j, where);
  root.only({"name", "description", "channels", "tare"});
  Calibration c;
  c.name = root.string_or("name", "unnamed");
  const auto& arr = root.array("channels");
  if (arr.empty()) root.fail("channels", "no channels");
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const JsonObject ch = root.element("channels", i);
    ch.only({"name", "sensor", "newtons_per_count", "zero_counts", "two_point"});
    ChannelCalibration cc;
    cc.name = ch.string_or("name", "channel" + std::to_string(i));
    cc.sensor = ch.string_or("sensor", "");
    const bool linear = ch.has("newtons_per_count");
    const bool two = ch.has("two_point");
    if (linear == two)
      ch.fail(linear ? "two_point" : "newtons_per_count",
              "give either newtons_per_count (with zero_counts) or two_point, not both or neither");
    if (linear) {
      cc.newtons_per_count = ch.number("newtons_per_count");
      cc.zero_counts = ch.number_or("zero_counts", 0.0);
    } else {
      const JsonObject tp = ch.object("two_point");
      tp.only({"counts_a", "newtons_a", "counts_b", "newtons_b"});
      const double ca = tp.number("counts_a"), na = tp.number("newtons_a");
      const double cb = tp.number("counts_b"), nb = tp.number("newtons_b");
      if (ca == cb) tp.fail("counts_b", "equals counts_a: two points at the same count give no slope");
      cc.newtons_per_count = (nb - na) / (cb - ca);
      cc.zero_counts = ca - na / cc.newtons_per_count;
    }
    if (cc.newtons_per_count == 0.0) ch.fail("newtons_per_count", "must not be zero");
    c.channels.push_back(cc);
  }
  if (auto t = root.optional_object("tare")) {
    t->only({"mode", "window_s", "zero_counts"});
    const std::string mode = t->string("mode");
    if (mode == "none") {
      c.tare.mode = TareMode::none;
    } else if (mode == "window") {
      c.tare.mode = TareMode::window;
      c.tare.window_s = t->number("window_s");
      if (c.tare.window_s <= 0) t->fail("window_s", "must be positive");
    } else if (mode == "explicit") {
      c.tare.mode = TareMode::explicit_offsets;
      const auto& z = t->array("zero_counts");
      if (z.size() != c.channels.size())
        t->fail("zero_counts", "has " + std::to_string(z.size()) + " values for " +
                                   std::to_string(c.channels.size()) + " channels");
      for (const auto& v : z) {
        if (!v.is_number()) t->fail("zero_counts", "expected numbers");
        c.tare.zero_counts.push_back(v.get<double>());
      }
    } else {
      t->fail("mode", "unknown tare mode '" + mode + "' (expected none, window or explicit)");
    }
  }
  return c;
}

Calibration Calibration::load(const std::filesystem::path& path) {
  return from_json(read_json_file(path), path.string());
}

void Calibration::check_channel_count(std::size_t layout_channels, const std::string& where) const {
  if (channels.size() != layout_channels)
    throw Error(where + ": field 'channels': calibration has " + std::to_string(channels.size()) +
                " channels but the frame layout has " + std::to_string(layout_channels) +
                " load channels");
}

nlohmann::json Calibration::to_json() const {
  nlohmann::json chans = nlohmann::json::array();
  for (const auto& ch : channels)
    chans.push_back({{"name", ch.name}, {"sensor", ch.sensor},
                     {"newtons_per_count", ch.newtons_per_count}, {"zero_counts", ch.zero_counts}});
  nlohmann::json tare;
  switch (this->tare.mode) {
    case TareMode::none: tare = {{"mode", "none"}}; break;
    case TareMode::window: tare = {{"mode", "window"}, {"window_s", this->tare.window_s}}; break;
    case TareMode::explicit_offsets:
      tare = {{"mode", "explicit"}, {"zero_counts", this->tare.zero_counts}};
      break;
  }
  return {{"name", name}, {"channels", chans}, {"tare", tare}};
}

}  // namespace furrow::decoder
