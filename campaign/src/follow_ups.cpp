#include "furrow/campaign/follow_ups.hpp"

#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/store/depth_setpoint.hpp"

namespace furrow::campaign {

std::int64_t queue_simulation_for(store::RunStore& st, const store::RunRow& run, const std::string& preset, bool* is_new) {
  if (is_new) *is_new = false;
  if (run.summary.sample_count == 0) return 0;
  jobs::JobQueue q(st.db());
  jobs::SimParams p;
  p.depth_setpoint_mm = run.info.depth_setpoint_mm;
  p.speed_setpoint_mps = run.info.speed_setpoint_mps;
  p.preset = preset;
  const auto [id, fresh] = q.enqueue(p);
  if (is_new) *is_new = fresh;
  return id;
}

std::int64_t queue_calibrated_work_for(store::RunStore& st, const store::RunRow& run, const std::string& preset,
                                       const StudyConfig::SoilCalibrationConfig& cal) {
  if (run.summary.sample_count == 0) return 0;
  jobs::JobQueue q(st.db());
  store::SoilModels models(st.db());
  const std::string base = simlink::SimPreset::load(preset).name;
  jobs::SimParams p;
  p.speed_setpoint_mps = run.info.speed_setpoint_mps;
  if (auto m = models.newest_for(base)) {
    p.depth_setpoint_mm = run.info.depth_setpoint_mm;
    p.preset = m->preset_path;
    p.soil_model = m->name;
    p.replicas = cal.sim_replicas;
    return q.enqueue(p).first;
  }
  const auto depths = depths_with_runs(st);
  if (depths.size() < 2) return 0;
  const double at = cal.calibrate_at_depth_mm > 0 ? cal.calibrate_at_depth_mm : *middle_depth(depths);
  bool has_runs = false;
  for (double d : depths) has_runs = has_runs || store::same_depth(d, at);
  if (!has_runs) return 0;  // the training depth has no complete run yet
  p.kind = jobs::JobKind::calibration;
  p.depth_setpoint_mm = at;
  p.preset = preset;
  p.replicas = cal.replicas;
  p.overrides = {{"soil_law", cal.soil_law}};
  return q.enqueue(p).first;
}

void queue_model_work(store::RunStore& st, const store::SoilModel& m, int sim_replicas, int soil_test_spheres) {
  jobs::JobQueue q(st.db());
  for (double d : depths_with_runs(st)) {
    jobs::SimParams p;
    p.depth_setpoint_mm = d;
    p.speed_setpoint_mps = m.speed_setpoint_mps;
    p.preset = m.preset_path;
    p.soil_model = m.name;
    p.replicas = sim_replicas;
    q.enqueue(p);
  }
  if (soil_test_spheres > 0) {
    jobs::SimParams p;
    p.kind = jobs::JobKind::soil_test;
    p.preset = m.preset_path;
    p.soil_model = m.name;
    p.overrides = {{"test", "triaxial"}, {"spec", {{"spheres", soil_test_spheres}}}};
    q.enqueue(p);
  }
}

}  // namespace furrow::campaign
