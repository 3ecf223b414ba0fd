// `furrow tine --c-kpa 20 --phi-deg 35 [--delta-deg 23] [--depths-mm 180,220,260] [--model both] [--json]`:
// the classical narrow-tine draft (McKyes & Ali 1977, Godwin & Spoor 1977) for a soil's c and phi,
// at the study's point by default (60 mm wide, 23 deg rake, 1 m/s). With `--target-n` instead of
// `--c-kpa`: the cohesion each target draft needs, and one cohesion for all. docs/tine-theory.md.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "furrow/analysis/tine_theory.hpp"
#include "furrow/common/error.hpp"

namespace furrow::app {

namespace {

using analysis::TineModel;

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// A library message names the struct's field; the user typed an option.
[[noreturn]] void rethrow_as_option(const std::invalid_argument& e) {
  const std::string what = e.what();
  static const std::pair<const char*, const char*> fields[] = {
      {"rake_deg + soil_tool_friction_angle_deg + friction_angle_deg", "--rake-deg, --delta-deg, --phi-deg"},
      {"soil_tool_friction_angle_deg", "--delta-deg"},
      {"friction_angle_deg", "--phi-deg"},
      {"cohesion_pa", "--c-kpa"},
      {"unit_weight_n_per_m3", "--unit-weight-kn"},
      {"adhesion_pa", "--adhesion-kpa"},
      {"width_m", "--width-mm"},
      {"rake_deg", "--rake-deg"},
      {"depth_m", "--depths-mm"},
      {"speed_mps", "--speed-mps"},
      {"target", "--target-n"},
  };
  for (const auto& [field, option] : fields)
    if (what.find(field) != std::string::npos) throw Error(std::string(option) + ": " + what);
  throw Error("tine: " + what);
}

const char* title(TineModel m) {
  return m == TineModel::mckyes_ali ? "McKyes & Ali (1977)" : "Godwin & Spoor (1977)";
}

struct TineArgs {
  std::optional<double> c_kpa, delta_deg;
  double phi_deg = 0, unit_weight_kn = 16, adhesion_kpa = 0, width_mm = 60, rake_deg = 23, speed_mps = 1;
  std::vector<double> depths_mm{180, 220, 260}, target_n;
  std::string model = "both";
  bool json = false;
};

// Options first, in their own units, so the message names what the user typed; the models asked for.
std::vector<TineModel> check_options(const TineArgs& ar, double delta) {
  const TineArgs* const a = &ar;  // read as the options were: a->name
  const bool fitting = !a->target_n.empty();
  if (fitting && a->c_kpa) throw Error("--c-kpa: not with --target-n (which finds c)");
  if (!fitting && !a->c_kpa) throw Error("--c-kpa: required (or --target-n to find the cohesion)");
  if (a->c_kpa && !(*a->c_kpa >= 0 && std::isfinite(*a->c_kpa))) throw Error("--c-kpa: must be >= 0 (got " + num(*a->c_kpa) + ")");
  if (!(a->phi_deg >= 0 && a->phi_deg < 60)) throw Error("--phi-deg: must be in [0, 60) (got " + num(a->phi_deg) + ")");
  if (!(delta >= 0 && delta <= a->phi_deg))
    throw Error("--delta-deg: must be in [0, phi = " + num(a->phi_deg) + "] (got " + num(delta) + ")");
  if (!(a->unit_weight_kn > 0 && std::isfinite(a->unit_weight_kn)))
    throw Error("--unit-weight-kn: must be > 0 (got " + num(a->unit_weight_kn) + ")");
  if (!(a->adhesion_kpa >= 0 && std::isfinite(a->adhesion_kpa)))
    throw Error("--adhesion-kpa: must be >= 0 (got " + num(a->adhesion_kpa) + ")");
  if (!(a->width_mm > 0 && std::isfinite(a->width_mm))) throw Error("--width-mm: must be > 0 (got " + num(a->width_mm) + ")");
  if (!(a->rake_deg > 0 && a->rake_deg <= 90)) throw Error("--rake-deg: must be in (0, 90] (got " + num(a->rake_deg) + ")");
  if (!(a->speed_mps >= 0 && std::isfinite(a->speed_mps))) throw Error("--speed-mps: must be >= 0 (got " + num(a->speed_mps) + ")");
  if (a->depths_mm.empty()) throw Error("--depths-mm: at least one depth");
  for (double d : a->depths_mm)
    if (!(d > 0 && std::isfinite(d))) throw Error("--depths-mm: each depth must be > 0 (got " + num(d) + ")");
  if (fitting && a->target_n.size() != a->depths_mm.size())
    throw Error("--target-n: one target per depth (got " + std::to_string(a->target_n.size()) + " targets for " +
                std::to_string(a->depths_mm.size()) + " depths)");
  for (double t : a->target_n)
    if (!(t > 0 && std::isfinite(t))) throw Error("--target-n: each target must be > 0 (got " + num(t) + ")");
  std::vector<TineModel> models;
  if (a->model == "both") {
    models = {TineModel::mckyes_ali, TineModel::godwin_spoor};
  } else if (const auto m = analysis::parse_tine_model(a->model)) {
    models = {*m};
  } else {
    throw Error("--model: must be mckyes-ali, godwin-spoor or both (got '" + a->model + "')");
  }
  return models;
}

struct TineCase {
  analysis::TineSoil soil;
  analysis::Tine tine;
  std::vector<double> depths_m;
};
TineCase tine_case(const TineArgs& ar, double delta) {
  const TineArgs* const a = &ar;  // read as the options were: a->name
  TineCase k;
  auto& soil = k.soil;
  auto& tine = k.tine;
  soil.cohesion_pa = a->c_kpa.value_or(0) * 1e3;
  soil.friction_angle_deg = a->phi_deg;
  soil.soil_tool_friction_angle_deg = delta;
  soil.unit_weight_n_per_m3 = a->unit_weight_kn * 1e3;
  soil.adhesion_pa = a->adhesion_kpa * 1e3;
  tine.width_m = a->width_mm / 1e3;
  tine.rake_deg = a->rake_deg;
  tine.depth_m = a->depths_mm.front() / 1e3;
  tine.speed_mps = a->speed_mps;
  for (double d : a->depths_mm) k.depths_m.push_back(d / 1e3);
  return k;
}

// --target-n: the cohesion each model needs for the target drafts.
void print_cohesion_fit(const TineArgs& ar, const std::vector<TineModel>& models, const analysis::TineSoil& soil,
                        const analysis::Tine& tine, const std::vector<double>& depths_m, nlohmann::json& out,
                        const std::string& head) {
  const TineArgs* const a = &ar;  // read as the options were: a->name
  out["target_n"] = a->target_n;
  if (!a->json) std::printf("cohesion for the target drafts: %s\n", head.c_str());
  for (TineModel m : models) {
    const auto fit = analysis::fit_cohesion(m, soil, tine, depths_m, a->target_n);
    nlohmann::json per = nlohmann::json::array();
    for (const auto& c : fit.per_depth_pa) per.push_back(c ? nlohmann::json(*c) : nlohmann::json());
    out["fit"][analysis::to_string(m)] = {{"per_depth_cohesion_pa", per},
                                          {"cohesion_pa", fit.cohesion_pa},
                                          {"draft_n", fit.draft_n},
                                          {"worst_relative_misfit", fit.worst_relative_misfit}};
    if (a->json) continue;
    std::printf("%s\n  depth/mm  target/N   c/kPa   draft at one c/N  misfit\n", title(m));
    for (std::size_t i = 0; i < depths_m.size(); ++i) {
      char c[16];
      if (fit.per_depth_pa[i])
        std::snprintf(c, sizeof c, "%.1f", *fit.per_depth_pa[i] / 1e3);
      else
        std::snprintf(c, sizeof c, "< 0");  // c = 0 already draws more
      std::printf("  %8g  %8.0f  %6s   %16.0f  %+5.1f %%\n", a->depths_mm[i], a->target_n[i], c, fit.draft_n[i],
                  100 * (fit.draft_n[i] / a->target_n[i] - 1));
    }
    std::printf("  one c for all depths: %.1f kPa (worst misfit %.1f %%)\n", fit.cohesion_pa / 1e3,
                100 * fit.worst_relative_misfit);
  }
  if (a->json) std::printf("%s\n", out.dump(2).c_str());
}

// The drafts of each model at each depth.
void print_drafts(const TineArgs& ar, const std::vector<TineModel>& models, const analysis::TineSoil& soil,
                  const analysis::Tine& tine, const std::vector<double>& depths_m, nlohmann::json& out,
                  const std::string& head) {
  const TineArgs* const a = &ar;  // read as the options were: a->name
  if (!a->json) std::printf("narrow-tine draft: c %s kPa, %s\n", num(*a->c_kpa).c_str(), head.c_str());
  bool bound = false;
  for (TineModel m : models) {
    nlohmann::json rows = nlohmann::json::array();
    std::vector<analysis::TineDraft> drafts;
    for (double d : depths_m) {
      analysis::Tine t = tine;
      t.depth_m = d;
      drafts.push_back(analysis::tine_draft(m, soil, t));
      nlohmann::json j = analysis::to_json(drafts.back());
      j["depth_m"] = d;
      rows.push_back(j);
    }
    out["models"][analysis::to_string(m)] = rows;
    if (a->json) continue;
    std::printf("%s", title(m));
    if (m == TineModel::godwin_spoor && drafts.front().critical_depth_m)
      std::printf(", critical depth %.0f mm (crescent above, lateral failure below)", *drafts.front().critical_depth_m * 1e3);
    std::printf("\n  depth/mm   draft/N  vertical/N  beta/deg  N_gamma     N_c     N_a  sides%s\n",
                m == TineModel::godwin_spoor ? "  lateral" : "");
    for (std::size_t i = 0; i < drafts.size(); ++i) {
      const auto& r = drafts[i];
      char beta[16];
      if (std::isfinite(r.failure_angle_deg))
        std::snprintf(beta, sizeof beta, "%.1f%s", r.failure_angle_deg, r.failure_angle_at_bound ? "*" : "");
      else
        std::snprintf(beta, sizeof beta, "-");
      bound = bound || r.failure_angle_at_bound;
      std::printf("  %8g  %8.0f  %10.0f  %8s  %7.3f  %6.3f  %6.3f  %3.0f %%", a->depths_mm[i], r.draft_n, r.vertical_n, beta,
                  r.n_gamma, r.n_c, r.n_a, 100 * r.side_share);
      if (m == TineModel::godwin_spoor) std::printf("  %5.0f %%", 100 * r.lateral_share);
      std::printf("\n");
    }
  }
  if (a->json) {
    std::printf("%s\n", out.dump(2).c_str());
    return;
  }
  std::printf("vertical: the soil's force on the tine, downward positive. N factors: McKyes-Ali's with the side "
              "factors, Godwin-Spoor's planar.\n");
  if (bound)
    std::printf("* beta on the 89 deg end of its range: the total still falls towards 90 deg, where the side "
                "crescents vanish (docs/tine-theory.md)\n");
}
}  // namespace

void register_tine(CLI::App& app) {
  auto* cmd = app.add_subcommand("tine", "Narrow-tine draft from the soil's c and phi (McKyes & Ali, Godwin & Spoor)");
  auto a = std::make_shared<TineArgs>();
  cmd->add_option("--c-kpa", a->c_kpa, "soil cohesion c, kPa (e.g. from `furrow soiltest triaxial`)");
  cmd->add_option("--phi-deg", a->phi_deg, "soil internal friction angle phi, degrees")->required();
  cmd->add_option("--delta-deg", a->delta_deg, "soil-tool friction angle delta, degrees (default 2/3 phi)");
  cmd->add_option("--unit-weight-kn", a->unit_weight_kn, "soil unit weight gamma, kN/m^3")->capture_default_str();
  cmd->add_option("--adhesion-kpa", a->adhesion_kpa, "soil-tool adhesion c_a, kPa")->capture_default_str();
  cmd->add_option("--width-mm", a->width_mm, "tine (point) width w, mm")->capture_default_str();
  cmd->add_option("--rake-deg", a->rake_deg, "rake angle alpha from the horizontal, degrees (90 = vertical)")->capture_default_str();
  cmd->add_option("--speed-mps", a->speed_mps, "travel speed v, m/s")->capture_default_str();
  cmd->add_option("--depths-mm", a->depths_mm, "working depths d, mm (comma separated)")->delimiter(',')->capture_default_str();
  cmd->add_option("--model", a->model, "mckyes-ali, godwin-spoor or both")->capture_default_str();
  cmd->add_option("--target-n", a->target_n,
                  "target drafts, N, one per depth (comma separated): print the cohesion they need instead")
      ->delimiter(',');
  cmd->add_flag("--json", a->json, "print the results as JSON");
  cmd->callback([a] {
    const bool fitting = !a->target_n.empty();
    const double delta = a->delta_deg.value_or(2.0 / 3.0 * a->phi_deg);
    const std::vector<TineModel> models = check_options(*a, delta);
    const TineCase k = tine_case(*a, delta);
    try {
      analysis::validate(k.soil, k.tine);
      nlohmann::json out = {{"soil", analysis::to_json(k.soil)}, {"tine", analysis::to_json(k.tine)}, {"depths_m", k.depths_m}};
      out["tine"].erase("depth_m");
      if (fitting) out["soil"].erase("cohesion_pa");
      const std::string head =
          "phi " + num(a->phi_deg) + " deg, delta " + num(delta) + " deg, gamma " + num(a->unit_weight_kn) + " kN/m^3" +
          (a->adhesion_kpa > 0 ? ", c_a " + num(a->adhesion_kpa) + " kPa" : "") + "; tine " + num(a->width_mm) +
          " mm wide at " + num(a->rake_deg) + " deg rake, " + num(a->speed_mps) + " m/s";
      if (fitting)
        print_cohesion_fit(*a, models, k.soil, k.tine, k.depths_m, out, head);
      else
        print_drafts(*a, models, k.soil, k.tine, k.depths_m, out, head);
    } catch (const std::invalid_argument& e) {
      rethrow_as_option(e);
    }
  });
}

}  // namespace furrow::app
