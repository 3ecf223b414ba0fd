// `furrow calibrate --db FILE --depth-mm 220 [--preset quick-long] [--soil-law cohesive|cemented]
// [--replicas N]`: finds the soil's one unknown (the contact cohesion, or the cemented bond's
// strength) whose simulated steady draft equals the field's mean at that depth
// (docs/calibration.md) and stores the soil model. `furrow soils [--json]` lists the models.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "furrow/comparison/soil_records.hpp"
#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/common/error.hpp"

namespace furrow::app {

void register_calibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate",
                                 "Calibrate the soil's one unknown (contact cohesion, or the cemented bond's strength) "
                                 "against the field runs at one depth");
  struct Args {
    std::string db = "furrow.db", preset, bed_cache, out_dir, law = simlink::soil_law_name(simlink::kDefaultSoilLaw);
    double depth_mm = 0, speed_mps = 0, tolerance = 0.03, first = 0;
    int replicas = 1, max_trials = 8, threads = 0;
    bool json = false, no_progress = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--db", a->db, "SQLite run store with the field runs")->capture_default_str();
  cmd->add_option("--depth-mm", a->depth_mm, "the training depth set-point, mm")->required();
  cmd->add_option("--speed-mps", a->speed_mps, "only runs at this speed (default: all at the depth)");
  cmd->add_option("--preset", a->preset,
                  "the base preset (quick-long, quick, paper, test, or a JSON file; default: the soil law's, quick-long for "
                  "cohesive, quick for cemented)");
  cmd->add_option("--soil-law", a->law,
                  "the soil fitted: cohesive (contact cohesion that re-forms; its one unknown the cohesion) or cemented "
                  "(the cemented bond; its one unknown the bond strength)")
      ->check(CLI::IsMember({"cohesive", "cemented"}))
      ->capture_default_str();
  cmd->add_option("--replicas", a->replicas, "passes per strength tried (the bed of seed + k/2, mirrored for odd k)")->capture_default_str();
  cmd->add_option("--max-trials", a->max_trials, "strengths tried at most")->capture_default_str();
  cmd->add_option("--tolerance", a->tolerance, "relative tolerance on the draft (with 2 standard errors of the replicas)")
      ->capture_default_str();
  cmd->add_option("--first-strength-pa", a->first,
                  "where the search starts (default: the store's nearest model of the same base, else 3e5)");
  cmd->add_option("--out-dir", a->out_dir, "trial passes and the soil preset (default: DB.soils beside the database)");
  cmd->add_option("--bed-cache", a->bed_cache, "where settled beds are cached");
  cmd->add_option("--threads", a->threads, "OpenMP threads (default: all cores)");
  cmd->add_flag("--json", a->json, "print the soil model as JSON");
  cmd->add_flag("--no-progress", a->no_progress, "no progress bars");
  cmd->callback([a] {
    if (!std::filesystem::exists(a->db)) throw Error("--db: " + a->db + ": no such file");
    if (!(a->depth_mm > 0)) throw Error("--depth-mm: must be > 0");
    if (a->replicas < 1 || a->replicas > 16) throw Error("--replicas: must be in 1..16");
    if (a->max_trials < 2 || a->max_trials > 40) throw Error("--max-trials: must be in 2..40");
    if (!(a->tolerance >= 0 && a->tolerance < 1)) throw Error("--tolerance: must be in [0, 1)");
    campaign::SoilCalibration c;
    c.db = a->db;
    c.depth_mm = a->depth_mm;
    if (a->speed_mps > 0) c.speed_mps = a->speed_mps;
    c.law = simlink::parse_soil_law(a->law, "--soil-law");
    c.base_preset = a->preset.empty() ? simlink::default_base_preset(c.law) : a->preset;
    c.replicas = a->replicas;
    c.settings.max_trials = a->max_trials;
    c.settings.relative_tolerance = a->tolerance;
    if (a->first != 0) {
      if (!(a->first > 0)) throw Error("--first-strength-pa: must be > 0");
      c.start = campaign::CalibrationStart{a->first, "", "given (--first-strength-pa)"};
    }
    c.out_dir = a->out_dir;
    c.bed_cache_dir = a->bed_cache;
    c.threads = a->threads;
    c.progress_bar = !a->no_progress;
    const store::SoilModel m = campaign::calibrate_soil(c);
    if (a->json) {
      std::printf("%s\n", m.to_json().dump(2).c_str());
      return;
    }
    const auto trials = comparison::soil_trials(m);
    std::printf("soil model %s: %s %.3g Pa (%s after %zu trials), target %.0f N at %g mm from %zu runs\n",
                m.name.c_str(), c.law == simlink::SoilLaw::cohesive ? "contact cohesion" : "bond strength", m.strength_pa, m.converged ? "converged" : "not converged", trials.size(), m.target_n,
                m.depth_setpoint_mm, m.run_ids.size());
    for (const auto& t : trials)
      std::printf("  %.4g Pa -> %.0f N (sd %.0f N)%s\n", t.strength_pa, t.mean_n, t.spread_n,
                  t.levels_off() ? "" : ", does not level off");
    std::printf("preset: %s\n", m.preset_path.c_str());
  });
}

void register_soils(CLI::App& app) {
  auto* cmd = app.add_subcommand("soils", "List the calibrated soil models");
  auto db = std::make_shared<std::string>("furrow.db");
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--db", *db, "SQLite run store")->capture_default_str();
  cmd->add_flag("--json", *json, "as JSON");
  cmd->callback([db, json] {
    if (!std::filesystem::exists(*db)) throw Error("--db: " + *db + ": no such file");
    store::RunStore st(*db);
    store::SoilModels models(st.db());
    const auto list = models.list();
    if (*json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& m : list) out.push_back(m.to_json());
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    if (list.empty()) std::printf("no calibrated soil models in %s\n", db->c_str());
    for (const auto& m : list)
      std::printf("%lld  %s  base %s  %.3g Pa  %s  trained at %g mm on %zu runs (%.0f N)  %s\n", static_cast<long long>(m.id),
                  m.name.c_str(), m.base_preset.c_str(), m.strength_pa, m.converged ? "converged" : "NOT converged",
                  m.depth_setpoint_mm, m.run_ids.size(), m.target_n, m.created_at.c_str());
  });
}

}  // namespace furrow::app
