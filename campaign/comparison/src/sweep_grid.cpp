#include "furrow/comparison/sweep_grid.hpp"

#include <string>

#include "furrow/comparison/errors.hpp"
#include "furrow/comparison/field_runs.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/sim_result/pass_summary.hpp"

namespace furrow::comparison {

SweepGrid sweep_grid(store::RunStore& st, std::int64_t id, const analysis::AsabeD497& asabe) {
  jobs::Sweeps sweeps(st.db());
  const auto sweep = sweeps.get(id);
  if (!sweep) throw NotFound("no sweep with id " + std::to_string(id));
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
        // A job of several replicas is judged by their mean, as the depth pages do.
        if (const auto pass = simlink::PassJobSummary::try_from_json(p.job->summary)) p.sim_mean_n = pass->mean_n();
        ++g.done;
      }
      if (const auto f = field_stats(runs, FieldSelection{d, v, kSweepSpeedToleranceMps})) {
        p.field_runs = f->runs;
        p.field_mean_n = f->mean;
        p.field_sd_n = f->sd;
      }
      p.asabe_n = asabe.draft_n(d, v);
      p.asabe_low_n = asabe.low_n(d, v);
      p.asabe_high_n = asabe.high_n(d, v);
      g.points.push_back(std::move(p));
    }
  return g;
}

}  // namespace furrow::comparison
