#pragma once
// Counts -> newtons for each load channel, and the tare that re-measures the zero offsets
// with the implement lifted at the start of a run.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::decoder {

struct ChannelCalibration {
  std::string name;
  std::string sensor;             // e.g. "CYB-602S"; informational
  double newtons_per_count = 1.0;
  double zero_counts = 0.0;       // counts read at zero load
  double newtons(double counts, double zero) const { return (counts - zero) * newtons_per_count; }
};

enum class TareMode { none, window, explicit_offsets };

struct TareSpec {
  TareMode mode = TareMode::none;
  double window_s = 0.0;                 // mode window: mean counts of [0, window_s)
  std::vector<double> zero_counts;       // mode explicit_offsets
};

struct Calibration {
  std::string name;
  std::vector<ChannelCalibration> channels;
  TareSpec tare;

  static Calibration from_json(const nlohmann::json& j, const std::string& where);
  static Calibration load(const std::filesystem::path& path);
  static const Calibration& builtin_default();
  static const std::string& builtin_default_json();
  nlohmann::json to_json() const;
  // Throws furrow::Error unless there is one channel per load channel of the layout.
  void check_channel_count(std::size_t layout_channels, const std::string& where) const;
};

}  // namespace furrow::decoder
