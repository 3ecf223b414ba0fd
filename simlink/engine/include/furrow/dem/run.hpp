#pragma once
// Running a scene: stepping with a progress bar, recording series and snapshots, writing the
// HDF5 result (+ XDMF for ParaView, + optional CSV), checkpoints and the JSON summary.
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "furrow/dem/scene.hpp"

namespace furrow::simlink {

struct RunOptions {
  std::filesystem::path out;                  // RESULT.h5
  std::optional<std::filesystem::path> csv_dir;
  std::optional<std::filesystem::path> restart;  // a checkpoint file (or a result file)
  int threads = 0;                            // 0 = OpenMP default
  bool progress = true;
};

struct RunSummary {
  std::int64_t steps = 0;  // steps run by this invocation
  std::int64_t total_steps = 0;
  double time_step_s = 0, stable_time_step_s = 0, simulated_time_s = 0;
  std::size_t particles = 0, sphere_contacts = 0, boundary_contacts = 0;
  BondCounts bonds;
  std::size_t bonds_total = 0;
  double wall_time_s = 0, particle_steps_per_s = 0;
  int threads = 1;
  nlohmann::json to_json() const;
};

RunSummary run_scene(Scene& scene, const RunOptions& options);

}  // namespace furrow::simlink
