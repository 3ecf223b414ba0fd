// furrow sweep: a grid of depths x speeds of one soil (and tool) queued as simulation jobs, one
// per point, deduplicated like every job; the report draws it at /report/sweep/ID.
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"

namespace furrow::app {

void register_sweep(CLI::App& app) {
  auto* cmd = app.add_subcommand("sweep", "Queue a grid of depths x speeds as simulation jobs (a report page per sweep)");
  struct Args {
    std::string db = "furrow.db", depths, speeds = "1.0", preset = "quick", soil, tool, name;
    int replicas = 1;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--db", a->db, "SQLite database")->capture_default_str();
  cmd->add_option("--depths", a->depths, "Depth set-points, mm: FROM:TO:STEP (150:300:30) or a list (180,220,260)")->required();
  cmd->add_option("--speeds", a->speeds, "Speeds, m/s: a list (0.8,1.0,1.2) or FROM:TO:STEP")->capture_default_str();
  cmd->add_option("--preset", a->preset, "Preset (bundled name or JSON file)")->capture_default_str();
  cmd->add_option("--soil", a->soil, "A calibrated soil model by name (furrow soils): its preset instead of --preset");
  cmd->add_option("--tool", a->tool, "Tool: a ToolSpec JSON or an STL mesh (default: the preset's)");
  cmd->add_option("--replicas", a->replicas, "Passes per point on independent beds")->capture_default_str()->check(CLI::Range(1, 16));
  cmd->add_option("--name", a->name, "Name of the sweep (default: sweep ID)");
  cmd->add_flag("--json", a->json, "Print the sweep as JSON");
  cmd->callback([a] {
    jobs::SweepSpec spec;
    spec.depths_mm = jobs::parse_grid_values(a->depths, "--depths");
    spec.speeds_mps = jobs::parse_grid_values(a->speeds, "--speeds");
    spec.preset = a->preset;
    spec.replicas = a->replicas;
    if (!a->tool.empty()) {
      if (!std::filesystem::is_regular_file(a->tool)) throw Error("--tool: " + a->tool + ": no such file");
      spec.tool = std::filesystem::absolute(a->tool).string();
    }
    store::RunStore st(a->db);
    if (!a->soil.empty()) {
      const auto m = store::SoilModels(st.db()).by_name(a->soil);
      if (!m) throw Error("--soil: no soil model named '" + a->soil + "' in " + a->db + " (furrow soils lists them)");
      spec.preset = m->preset_path;
      spec.soil_model = m->name;
    }
    jobs::Sweeps sweeps(st.db());
    const auto [sweep, added] = sweeps.add(spec, a->name);
    if (a->json) {
      std::printf("%s\n", sweep.to_json().dump(2).c_str());
      return;
    }
    const std::size_t n = spec.depths_mm.size() * spec.speeds_mps.size();
    std::printf("sweep %lld (%s): %zu points, %d new jobs queued, %zu already in the queue; report /report/sweep/%lld\n",
                static_cast<long long>(sweep.id), sweep.name.c_str(), n, added, n - std::size_t(added),
                static_cast<long long>(sweep.id));
  });
}

}  // namespace furrow::app
