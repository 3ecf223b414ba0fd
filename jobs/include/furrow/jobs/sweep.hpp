#pragma once
// A sweep: the grid of depths x speeds of one soil and tool, queued as one job per point (each
// deduplicated like every job, so a point the study already ran is not run again), kept so
// that its report page can show the grid (docs/api.md, "Sweeps"; table sweeps, schema v9).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::jobs {

// "150:300:30" (from, to inclusive, step), "0.8,1.0,1.2", or one number; throws furrow::Error
// naming `what` for anything else, a step <= 0, or more than 1000 values.
std::vector<double> parse_grid_values(const std::string& text, const std::string& what);

struct SweepSpec {
  std::vector<double> depths_mm, speeds_mps;
  std::string preset = "quick";  // a bundled preset, or a soil model's preset file
  std::string soil_model;        // the calibrated soil model that preset is (empty: none)
  std::string tool;              // empty: the preset's tool
  int replicas = 1;
  // The job of one grid point.
  SimParams point(double depth_mm, double speed_mps) const;
  nlohmann::json to_json() const;
  // Throws furrow::Error naming the field.
  static SweepSpec from_json(const nlohmann::json& j);
};

struct Sweep {
  std::int64_t id = 0;
  std::string name, created_at;
  SweepSpec spec;
  nlohmann::json to_json() const;  // id, name, created_at, spec, points
};

class Sweeps {
 public:
  explicit Sweeps(sql::Database& db) : db_(db) {}
  // Queues every point (returns how many jobs were new) and records the sweep.
  std::pair<Sweep, int> add(const SweepSpec& spec, const std::string& name);
  std::optional<Sweep> get(std::int64_t id);
  std::vector<Sweep> list();

 private:
  sql::Database& db_;
};

}  // namespace furrow::jobs
