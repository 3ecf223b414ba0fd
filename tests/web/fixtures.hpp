#pragma once
// A study made up for the report tests: field runs with a known draft curve stored directly in
// the run store, and done simulation jobs whose result files are written here in the layout
// run_subsoiler writes (so nothing depends on the DEM running).
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/h5.hpp"
#include "furrow/store/run_store.hpp"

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
