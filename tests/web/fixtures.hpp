#pragma once
// A study made up for the report tests: field runs with a known draft curve stored directly in
// the run store, done simulation jobs whose result files are written here in the layout
// run_subsoiler writes (so nothing depends on the DEM running), a calibrated soil model with
// jobs of several replicas run on it, and the soil laboratory's triaxial records.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/store/soil_tests.hpp"

namespace furrow::testing {

struct FieldCurveSpec {
  double depth_mm = 220, speed_mps = 1.0;
  int repeat = 1;
  double mean_n = 4268, peak_to_peak_n = 2000;
  double rate_hz = 100, duration_s = 30, tare_s = 2, entry_s = 1;
  unsigned seed = 1;
};

// The draft: 0 while the implement is lifted, a linear rise over the entry, then the mean with
// two sines and uniform noise whose extremes make about the peak-to-peak.
inline double field_draft(const FieldCurveSpec& s, double t, std::mt19937& rng) {
  if (t < s.tare_s) return 0.0;
  if (t < s.tare_s + s.entry_s) return s.mean_n * (t - s.tare_s) / s.entry_s;
  std::uniform_real_distribution<double> u(-1, 1);
  return s.mean_n + s.peak_to_peak_n * (0.25 * std::sin(2.1 * t) + 0.15 * std::sin(7.3 * t + s.seed) + 0.1 * u(rng));
}

// A complete run with its automatic (MSER-5) summary; returns its id.
inline std::int64_t add_field_run(store::RunStore& st, const FieldCurveSpec& s) {
  store::RunInfo info;
  info.name = std::to_string(int(s.depth_mm)) + " mm #" + std::to_string(s.repeat);
  info.source = "test";
  info.depth_setpoint_mm = s.depth_mm;
  info.speed_setpoint_mps = s.speed_mps;
  info.repeat = s.repeat;
  info.soil.moisture_pct = 19;
  info.layout = info.calibration = info.geometry = nlohmann::json::object();
  const auto id = st.create_run(info, store::RunState::open);
  std::mt19937 rng(s.seed);
  const auto n = static_cast<std::size_t>(s.duration_s * s.rate_hz);
  std::vector<decoder::Sample> samples(n);
  for (std::size_t i = 0; i < n; ++i) {
    samples[i].seq = i;
    samples[i].t_s = double(i) / s.rate_hz;
    samples[i].draft_n = field_draft(s, samples[i].t_s, rng);
    samples[i].vertical_n = 0.3 * samples[i].draft_n;
    samples[i].counts = {NAN, NAN, NAN};
  }
  {
    sql::Transaction tx(st.db());
    st.append_samples(id, samples);
    decoder::DecodeCounters c;
    c.samples = n;
    c.good_frames = n;
    c.frames_lost = s.seed;  // a value the runs page must show
    st.finish_run(id, store::summarise(samples, c, {}), store::RunState::complete);
    tx.commit();
  }
  return id;
}

struct SimCurveSpec {
  double depth_mm = 220, speed_mps = 1.0;
  double mean_n = 3630, peak_to_peak_n = 800, steady_start_s = 0.64, duration_s = 0.8, dt_s = 1e-3;
  double rise_n = 0;  // a straight rise added across the window: a curve that does not level off
  std::string preset = "quick";
  // The pass's preset and summary as the study writes them (attributes preset_json and
  // summary_json); empty: not written, as in files of before.
  std::string preset_json, summary_json;
};

// The result file's layout (simlink/include/furrow/simlink/subsoiler.hpp, docs/subsoiler.md).
inline void write_sim_result(const std::string& path, const SimCurveSpec& s) {
  h5::File f(path, h5::File::Mode::create_truncate);
  const auto root = f.root();
  std::vector<double> t, x, d, v, l;
  std::vector<std::int64_t> broken;
  const auto n = static_cast<std::size_t>(s.duration_s / s.dt_s) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = double(i) * s.dt_s;
    t.push_back(ti);
    x.push_back(-0.02 + s.speed_mps * ti);
    const double rise = std::min(1.0, ti / s.steady_start_s);
    const double tail = ti >= s.steady_start_s ? (ti - s.steady_start_s) / (s.duration_s - s.steady_start_s) - 0.5 : 0.0;
    d.push_back(s.mean_n * rise + (ti >= s.steady_start_s ? 0.5 * s.peak_to_peak_n * std::sin(90.0 * ti) : 0.0) +
                s.rise_n * tail);
    v.push_back(0.2 * d.back());
    l.push_back(0.0);
    broken.push_back(static_cast<std::int64_t>(i / 10));
  }
  root.set_attr("depth_mm", s.depth_mm);
  root.set_attr("speed_mps", s.speed_mps);
  root.set_attr("preset", s.preset);
  root.set_attr("steady_start_s", s.steady_start_s);
  root.set_attr("steady_mean_n", s.mean_n);
  root.set_attr("steady_std_n", s.peak_to_peak_n / (2 * std::sqrt(2.0)));
  root.set_attr("peak_to_peak_n", s.peak_to_peak_n);
  if (!s.preset_json.empty()) root.set_attr("preset_json", s.preset_json);
  if (!s.summary_json.empty()) root.set_attr("summary_json", s.summary_json);
  const auto g = root.create_group("draft");
  g.write("time_s", t);
  g.write("tool_x_m", x);
  g.write("draft_n", d);
  g.write("vertical_n", v);
  g.write("lateral_n", l);
  g.write("bonds_broken", broken);
}

// A job taken through the queue to done, holding `result_path`; returns its id.
inline std::int64_t add_done_job(store::RunStore& st, const SimCurveSpec& s, const std::string& result_path,
                                 bool write_file = true) {
  if (write_file) write_sim_result(result_path, s);
  jobs::JobQueue q(st.db());
  jobs::SimParams p;
  p.depth_setpoint_mm = s.depth_mm;
  p.speed_setpoint_mps = s.speed_mps;
  p.preset = s.preset;
  const auto [id, added] = q.enqueue(p);
  const auto claimed = q.claim("test-worker");
  if (!claimed || claimed->id != id) throw std::runtime_error("test: could not claim job " + std::to_string(id));
  const nlohmann::json summary = {{"steady_mean_n", s.mean_n}, {"peak_to_peak_n", s.peak_to_peak_n},
                                  {"steady_start_s", s.steady_start_s}};
  if (!q.complete(id, "test-worker", result_path, summary)) throw std::runtime_error("test: could not complete job");
  return id;
}

// A done job of several replicas (passes on other arrangements of the bed) run with the soil model `soil_model`:
// one result file per replica, replica k's steady mean `replica_means[k]`, and the summary
// campaign/src/sim_runner.cpp writes (the first replica's figures, then `replicas`, `replica_mean_n`,
// `replica_spread_n`, `replica_levels_off` and `soil_model`). Returns the job's id.
inline std::int64_t add_done_replica_job(store::RunStore& st, SimCurveSpec s, const std::vector<double>& replica_means,
                                         const std::string& dir, const std::string& soil_model) {
  const std::string base = dir + "/job-" + std::to_string(int(s.depth_mm));
  s.preset = soil_model;  // a calibrated preset is named after its model
  nlohmann::json passes = nlohmann::json::array();
  double sum = 0;
  for (std::size_t k = 0; k < replica_means.size(); ++k) {
    SimCurveSpec r = s;
    r.mean_n = replica_means[k];
    const std::string file = base + (k == 0 ? std::string() : "-r" + std::to_string(k + 1)) + ".h5";
    write_sim_result(file, r);
    passes.push_back({{"steady_mean_n", r.mean_n}, {"peak_to_peak_n", r.peak_to_peak_n}, {"steady_start_s", r.steady_start_s},
                      {"levels_off", true}, {"file", file}});
    sum += r.mean_n;
  }
  const double n = double(replica_means.size()), mean = sum / n;
  double ss = 0;
  for (double m : replica_means) ss += (m - mean) * (m - mean);
  nlohmann::json summary = passes.front();
  summary["soil_model"] = soil_model;
  if (replica_means.size() > 1) {
    summary["replicas"] = passes;
    summary["replica_mean_n"] = mean;
    summary["replica_spread_n"] = std::sqrt(ss / (n - 1));
    summary["replica_levels_off"] = true;
  }
  jobs::JobQueue q(st.db());
  jobs::SimParams p;
  p.depth_setpoint_mm = s.depth_mm;
  p.speed_setpoint_mps = s.speed_mps;
  p.preset = dir + "/" + soil_model + ".json";
  p.soil_model = soil_model;
  p.replicas = static_cast<int>(replica_means.size());
  const auto [id, added] = q.enqueue(p);
  const auto claimed = q.claim("test-worker");
  if (!claimed || claimed->id != id) throw std::runtime_error("test: could not claim job " + std::to_string(id));
  if (!q.complete(id, "test-worker", base + ".h5", summary)) throw std::runtime_error("test: could not complete job");
  return id;
}

// A soil model as `furrow calibrate` stores it (campaign/src/soil_calibration.cpp): the quick preset's
// soil with the cemented bond of 2.1e5 Pa, trained at `depth_mm` on `target_n`, found in three
// trials of two replicas (the second of them does not level off). The name holds a '+', as
// calibrated names do ("%.4g" of the strength), so links must encode it.
inline store::SoilModel make_soil_model(double depth_mm, double target_n, const std::vector<std::int64_t>& run_ids) {
  store::SoilModel m;
  m.name = "quick-cemented-2.1e+05-5eed0001";
  m.base_preset = "quick";
  m.preset_hash = "5eed0001";
  m.preset_path = "/tmp/furrow-test.soils/" + m.name + ".json";
  const nlohmann::json contact = {{"normal_stiffness_n_per_m", 400000.0}, {"shear_stiffness_n_per_m", 350000.0},
                                  {"friction", 0.93}, {"damping_ratio_normal", 0.8}, {"damping_ratio_shear", 0.6}};
  m.preset = {{"name", m.name},
              {"rest_before_bonding_s", 0.03},
              {"bed",
               {{"radius_min_m", 0.006},
                {"radius_ratio", 3},
                {"soil_contact", contact},
                {"wall_contact", contact},
                {"bond",
                 {{"radius_multiplier", 1.0}, {"stiffness_rule", "contact"}, {"normal_strength_pa", 2.1e5},
                  {"shear_strength_pa", 2.1e5}}}}}};
  m.depth_setpoint_mm = depth_mm;
  m.speed_setpoint_mps = 1.0;
  m.target_n = target_n;
  m.run_ids = run_ids;
  m.strength_pa = 2.1e5;
  m.converged = true;
  auto trial = [](double strength, double a, double b, bool level) {
    const double mean = (a + b) / 2, spread = std::abs(a - b) / std::sqrt(2.0);
    return nlohmann::json{{"strength_pa", strength}, {"replica_means_n", {a, b}}, {"replica_levels_off", {true, level}},
                          {"replica_sems_n", {40.0, 45.0}}, {"mean_n", mean}, {"spread_n", spread},
                          {"sem_n", std::max(spread, 42.6) / std::sqrt(2.0)}, {"levels_off", level},
                          {"wall_time_s", 610.0}, {"result_files", nlohmann::json::array()}};
  };
  m.calibration = {{"strength_pa", 2.1e5},
                   {"converged", true},
                   {"stop_reason", "within 2 standard errors of the target"},
                   {"trials", {trial(3e5, 4650, 4770, true), trial(1e5, 3350, 3430, false), trial(2.1e5, 4240, 4310, true)}},
                   {"settings",
                    {{"target_n", target_n}, {"first_strength_pa", 3e5}, {"strength_min_pa", 1e3}, {"strength_max_pa", 1e7},
                     {"bracket_factor", 3}, {"relative_tolerance", 0.03}, {"max_trials", 8}}},
                   {"replicas", 2},
                   {"field_sd_n", 85.0}};
  m.created_at = "2026-12-15T10:00:00Z";
  return m;
}

// A triaxial series as `furrow soiltest triaxial` stores it (store::SoilTestRecord: the summary
// TriaxialResult::to_json prints, and the curves) of a Mohr-Coulomb soil of c and phi: each peak is
// exactly sigma_1f = sigma_3 N_phi + 2 c sqrt(N_phi), N_phi = tan^2(45 + phi/2), reached at 3 %
// axial strain on a curve q = q_peak (e / 0.03) exp(1 - e / 0.03), which then falls (straight)
// to the plateau of the remoulded soil, c = residual_c_kpa and the same phi, from 9 % to 15 %:
// so each residual (the last tenth's mean) and the residual envelope are exactly that soil's.
// With one confining pressure both fits are null, as the command stores them.
inline store::SoilTestRecord make_triaxial_record(const std::string& soil, double c_kpa, double phi_deg,
                                                  const std::vector<double>& confining_kpa = {25, 50, 100},
                                                  double porosity = 0.405, std::int64_t spheres = 5000,
                                                  double residual_c_kpa = 0) {
  constexpr double pi = 3.14159265358979323846;
  const double t = std::tan((45 + phi_deg / 2) * pi / 180), n_phi = t * t;
  nlohmann::json tests = nlohmann::json::array(), curves = nlohmann::json::array();
  for (std::size_t k = 0; k < confining_kpa.size(); ++k) {
    const double s3 = confining_kpa[k], q_peak = s3 * n_phi + 2 * c_kpa * std::sqrt(n_phi) - s3;
    const double q_res = s3 * n_phi + 2 * residual_c_kpa * std::sqrt(n_phi) - s3;
    std::vector<double> e, q, ev;
    double tail = 0;
    int tail_n = 0;
    for (int i = 0; i <= 50; ++i) {
      e.push_back(0.15 * i / 50.0);
      const double x = e.back();
      const double q_fall = q_peak + (q_res - q_peak) * std::min(1.0, (x - 0.03) / 0.06);
      q.push_back(x <= 0.03 ? q_peak * (x / 0.03) * std::exp(1 - x / 0.03) : q_fall);
      ev.push_back(0.002 * i / 50.0 - 0.04 * (e.back() / 0.15) * (e.back() / 0.15));
      if (e.back() >= 0.135) tail += q.back(), ++tail_n;
    }
    tests.push_back({{"confining_kpa", s3}, {"peak_deviator_kpa", q_peak}, {"axial_strain_at_peak", 0.03},
                     {"residual_deviator_kpa", tail / tail_n}, {"residual_after_peak", true}, {"bonds_broken", 4000 + 100 * static_cast<int>(k)},
                     {"final_volumetric_strain", ev.back()}, {"servo_max_error", 0.027}, {"servo_mean_error", 0.0034},
                     {"strain_rate_per_s", 0.125}, {"inertial_number", 0.001}, {"steps", 89320}, {"wall_time_s", 104.0}});
    curves.push_back({{"confining_kpa", s3}, {"axial_strain", e}, {"volumetric_strain", ev}, {"deviator_kpa", q}});
  }
  store::SoilTestRecord r;
  r.soil = soil;
  r.kind = "triaxial";
  r.preset_hash = "5eed0001";
  r.summary = {{"kind", "triaxial"},
               {"preset", soil},
               {"spec", {{"spheres", spheres}, {"seed", 1}, {"confining_kpa", confining_kpa}, {"final_axial_strain", 0.15}}},
               {"sample",
                {{"spheres", spheres}, {"bonds", 8639}, {"porosity", porosity}, {"bulk_porosity", porosity + 0.012},
                 {"side_m", {0.19, 0.19, 0.38}}, {"mean_diameter_m", 0.0241}}},
               {"tests", tests},
               {"wall_time_s", 347.0}};
  auto fit = [&](double c) {
    return confining_kpa.size() < 2
               ? nlohmann::json(nullptr)
               : nlohmann::json{{"cohesion_kpa", c}, {"friction_angle_deg", phi_deg}, {"residual_kpa", 0.0},
                                {"cohesion_se_kpa", confining_kpa.size() > 2 ? nlohmann::json(0.0) : nlohmann::json(nullptr)},
                                {"points", confining_kpa.size()}};
  };
  r.summary["mohr_coulomb"] = fit(c_kpa);
  r.summary["mohr_coulomb_residual"] = fit(residual_c_kpa);
  r.curves = {{"tests", curves}};
  r.h5_path = "/tmp/furrow-test-triaxial-" + soil + ".h5";
  r.created_at = "2026-12-20T09:00:00Z";
  return r;
}

// The study's three depths, two repeats each, and the simulated value at each depth (Table 2).
struct Study {
  std::vector<std::int64_t> runs;  // 180 #1, 180 #2, 220 #1, ...
  std::vector<std::int64_t> jobs;
};
inline Study add_study(store::RunStore& st, const std::string& dir, double duration_s = 20) {
  Study s;
  const double depth[] = {180, 220, 260}, field[] = {2834, 4268, 5428}, sim[] = {2750, 3630, 5040};
  for (int k = 0; k < 3; ++k) {
    for (int rep = 1; rep <= 2; ++rep) {
      FieldCurveSpec f;
      f.depth_mm = depth[k];
      f.repeat = rep;
      f.mean_n = field[k] + (rep == 1 ? -60 : 60);
      f.peak_to_peak_n = 2000 * field[k] / 4268;
      f.duration_s = duration_s;
      f.seed = static_cast<unsigned>(10 * k + rep);
      s.runs.push_back(add_field_run(st, f));
    }
    SimCurveSpec sc;
    sc.depth_mm = depth[k];
    sc.mean_n = sim[k];
    s.jobs.push_back(add_done_job(st, sc, dir + "/sim-" + std::to_string(int(depth[k])) + ".h5"));
  }
  return s;
}

// Counts the occurrences of `needle` in `hay`.
inline std::size_t count_of(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + needle.size())) ++n;
  return n;
}

}  // namespace furrow::testing
