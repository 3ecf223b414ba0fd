// A sweep's grid for its page, /api/sweeps/{id} and its CSV: each depth x speed point with its
// job, the simulated steady draft, the field runs there and ASABE D497.
#include <cmath>
#include <cstdio>

#include "furrow/jobs/sweep.hpp"
#include "furrow/web/report.hpp"

namespace furrow::web {

namespace {
std::optional<double> summary_mean(const jobs::Job& j) {
  // A job of several replicas is judged by their mean, as the depth pages do.
  for (const char* key : {"replica_mean_n", "steady_mean_n"})
    if (j.summary.is_object() && j.summary.contains(key) && j.summary[key].is_number()) return j.summary[key].get<double>();
  return std::nullopt;
}
nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
}  // namespace

SweepGrid sweep_grid(store::RunStore& st, std::int64_t id, const AsabeParams& asabe) {
  jobs::Sweeps sweeps(st.db());
  const auto sweep = sweeps.get(id);
  if (!sweep) throw HttpError(404, "no sweep with id " + std::to_string(id));
  SweepGrid g;
  g.sweep = sweep->to_json();
  jobs::JobQueue q(st.db());
  const auto runs = st.list_runs();
  for (double d : sweep->spec.depths_mm)
    for (double v : sweep->spec.speeds_mps) {
      SweepPoint p;
      p.depth_mm = d;
      p.speed_mps = v;
      p.job = q.newest_with(sweep->spec.point(d, v));
      if (p.job && p.job->state == jobs::JobState::done) {
        p.sim_mean_n = summary_mean(*p.job);
        ++g.done;
      }
      // The field runs that fall on the point: its depth and speed set-points.
      std::vector<double> means;
      for (const auto& r : runs)
        if (r.state == store::RunState::complete && r.summary.mean_draft_n && std::abs(r.info.depth_setpoint_mm - d) < 0.5 &&
            std::abs(r.info.speed_setpoint_mps - v) < 0.05)
          means.push_back(*r.summary.mean_draft_n);
      p.field_runs = int(means.size());
      if (!means.empty()) {
        double sum = 0;
        for (double m : means) sum += m;
        const double mean = sum / double(means.size());
        double ss = 0;
        for (double m : means) ss += (m - mean) * (m - mean);
        p.field_mean_n = mean;
        p.field_sd_n = means.size() > 1 ? std::sqrt(ss / double(means.size() - 1)) : 0.0;
      }
      p.asabe_n = asabe.draft_n(d, v);
      p.asabe_low_n = asabe.low_n(d, v);
      p.asabe_high_n = asabe.high_n(d, v);
      g.points.push_back(std::move(p));
    }
  return g;
}

nlohmann::json SweepGrid::to_json() const {
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : points)
    pts.push_back({{"depth_mm", p.depth_mm},
                   {"speed_mps", p.speed_mps},
                   {"job_id", p.job ? nlohmann::json(p.job->id) : nlohmann::json(nullptr)},
                   {"state", p.job ? nlohmann::json(jobs::job_state_name(p.job->state)) : nlohmann::json(nullptr)},
                   {"percent", p.job ? 100.0 * p.job->progress : 0.0},
                   {"sim_mean_n", opt(p.sim_mean_n)},
                   {"field_runs", p.field_runs},
                   {"field_mean_n", opt(p.field_mean_n)},
                   {"field_sd_n", opt(p.field_sd_n)},
                   {"asabe_n", p.asabe_n},
                   {"asabe_low_n", p.asabe_low_n},
                   {"asabe_high_n", p.asabe_high_n}});
  return {{"sweep", sweep}, {"done", done}, {"points", pts}};
}

std::string SweepGrid::to_csv() const {
  std::string out = "depth_mm,speed_mps,job_id,state,percent,sim_mean_n,field_runs,field_mean_n,field_sd_n,asabe_n,asabe_low_n,asabe_high_n\n";
  auto num = [](const std::optional<double>& v, const char* f = "%.1f") {
    if (!v) return std::string();
    char b[48];
    std::snprintf(b, sizeof b, f, *v);
    return std::string(b);
  };
  for (const auto& p : points) {
    out += num(p.depth_mm, "%g") + "," + num(p.speed_mps, "%g") + "," + (p.job ? std::to_string(p.job->id) : "") + "," +
           (p.job ? jobs::job_state_name(p.job->state) : "") + "," + num(p.job ? 100.0 * p.job->progress : 0.0) + "," +
           num(p.sim_mean_n) + "," + std::to_string(p.field_runs) + "," + num(p.field_mean_n) + "," + num(p.field_sd_n) + "," +
           num(p.asabe_n) + "," + num(p.asabe_low_n) + "," + num(p.asabe_high_n) + "\n";
  }
  return out;
}

}  // namespace furrow::web
