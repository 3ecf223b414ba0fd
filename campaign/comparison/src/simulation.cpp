#include "furrow/comparison/simulation.hpp"

#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/store/depth_setpoint.hpp"

namespace furrow::comparison {

namespace {
// The first replica's steady figures (from its file, or from the job's summary).
void take_figures(SimAtDepth& s, const simlink::SteadyFigures& f) {
  s.mean = f.steady_mean_n;
  s.p2p = f.peak_to_peak_n;
  s.steady_start = f.steady_start_s;
  s.levels_off = f.levels_off;
  s.trend_n = f.steady_trend_n;
  s.trend_share = f.steady_trend_share;
}

// A done job of several replicas: each replica's mean, whether it levels off and its file, then
// their mean, spread and levels_off in place of the first replica's.
void take_replicas(SimAtDepth& s, const simlink::PassJobSummary& sum) {
  for (const auto& r : sum.replicas) s.replicas.push_back({r.steady_mean_n, r.levels_off, r.file});
  if (s.replicas.size() < 2) {
    s.replicas.clear();  // one pass: the job's own figures are its replica's
    return;
  }
  // The first replica is the job's result file (a replica read back on a resume carries no
  // file of its own).
  if (s.replicas.front().file.empty()) s.replicas.front().file = s.job->result_path;
  const auto figures = simlink::PassJobSummary::of_replicas(sum.replicas);
  s.mean = sum.replica_mean_n.value_or(*figures.replica_mean_n);
  s.spread_n = sum.replica_spread_n.value_or(*figures.replica_spread_n);
  s.levels_off = sum.replica_levels_off.value_or(*figures.replica_levels_off);
}
}  // namespace

SimAtDepth sim_at(jobs::JobQueue& q, double depth_mm, bool curve) {
  auto job = q.for_depth(depth_mm);
  if (!job) return {};
  return sim_of(std::move(*job), curve);
}

SimAtDepth sim_of(jobs::Job job, bool curve) {
  SimAtDepth s;
  s.job = std::move(job);
  s.soil_model = s.job->params.soil_model;
  if (s.job->state != jobs::JobState::done) return s;
  const auto summary = simlink::PassJobSummary::try_from_json(s.job->summary);
  if (s.soil_model.empty() && summary) s.soil_model = summary->soil_model;
  if (!s.job->result_path.empty()) {
    try {
      s.result = simlink::PassResult::read(s.job->result_path, curve);
      take_figures(s, *s.result);
      if (summary) take_replicas(s, *summary);
      return s;
    } catch (const std::exception& e) {
      s.error = e.what();
    }
  } else {
    s.error = "the job has no result file";
  }
  // The job's summary has the same figures when the file is gone.
  if (summary) {
    take_figures(s, summary->first);
    take_replicas(s, *summary);
  }
  return s;
}

const char* sim_role_name(SimRole r) {
  switch (r) {
    case SimRole::as_printed: return "as printed";
    case SimRole::training: return "training";
    case SimRole::held_out: return "held-out";
    case SimRole::none: break;
  }
  return "";
}

SimRole sim_role(const SimAtDepth& s, double depth_mm, const store::SoilModel* model) {
  if (!s.job) return SimRole::none;
  if (s.soil_model.empty()) return SimRole::as_printed;
  if (!model) return SimRole::none;  // its model is gone from the store: where it was trained is not known
  return store::same_depth(model->depth_setpoint_mm, depth_mm) ? SimRole::training : SimRole::held_out;
}

const store::SoilModel* find_model(const std::vector<store::SoilModel>& models, const std::string& name) {
  if (name.empty()) return nullptr;
  for (const auto& m : models)
    if (m.name == name) return &m;
  return nullptr;
}

}  // namespace furrow::comparison
