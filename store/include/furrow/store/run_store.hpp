#pragma once
// Field runs and their samples in one SQLite file.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::store {

struct SoilNotes {
  std::optional<double> moisture_pct;
  std::optional<double> porosity;
  std::optional<std::string> texture;
  std::optional<std::string> notes;
};

// What is known when a run starts.
struct RunInfo {
  std::string name;
  std::string source;             // "file:PATH", "serial:///dev/ttyUSB0", ...
  double depth_setpoint_mm = 0;
  double speed_setpoint_mps = 0;
  int repeat = 1;
  SoilNotes soil;
  nlohmann::json layout, calibration, geometry;
};

// What is known when it ends.
struct RunSummary {
  decoder::DecodeCounters counters;
  std::array<double, 3> tare_zero_counts{};
  std::int64_t sample_count = 0;
  double duration_s = 0;
  std::optional<double> mean_draft_n;      // steady-state mean (MSER-5 window)
  std::optional<double> steady_start_s;
  std::optional<double> draft_stddev_n;
  std::optional<double> draft_peak_to_peak_n;
};

struct RunRow {
  std::int64_t id = 0;
  std::string state;  // open, complete, interrupted
  std::string started_at, ended_at;
  RunInfo info;
  RunSummary summary;
  nlohmann::json to_json() const;
};

// The schema, one migration per version (docs/store.md).
const std::vector<std::string_view>& migrations();

class RunStore {
 public:
  explicit RunStore(const std::filesystem::path& db_path);
  sql::Database& db() { return db_; }

  std::int64_t create_run(const RunInfo& info, const std::string& state = "open");
  void append_samples(std::int64_t run_id, std::span<const decoder::Sample> samples);
  void finish_run(std::int64_t run_id, const RunSummary& summary, const std::string& state = "complete");
  void delete_run(std::int64_t run_id);

  std::vector<RunRow> list_runs();
  std::optional<RunRow> get_run(std::int64_t run_id);
  std::vector<decoder::Sample> samples(std::int64_t run_id);

 private:
  sql::Database db_;
  sql::Statement insert_sample_;
};

// Summary statistics of a run's samples: steady state by MSER-5 on the draft.
RunSummary summarise(std::span<const decoder::Sample> samples, const decoder::DecodeCounters& counters,
                     const std::array<double, 3>& tare_zero_counts);

std::string utc_now_iso8601();

}  // namespace furrow::store
