#include "furrow/campaign/study_config.hpp"

#include "furrow/common/error.hpp"
#include "furrow/simlink/calibration.hpp"

namespace furrow::campaign {

void StudyConfig::read(const JsonObject& o) {
  auto& c = *this;
  c.queue_simulations = o.boolean_or("queue_simulations", c.queue_simulations);
  c.sim_preset = o.string_or("sim_preset", c.sim_preset);
  c.run_worker = o.boolean_or("run_worker", c.run_worker);
  c.result_dir = o.string_or("result_dir", c.result_dir);
  c.bed_cache_dir = o.string_or("bed_cache_dir", c.bed_cache_dir);
  c.worker_threads = static_cast<int>(o.integer_in("worker_threads", c.worker_threads, 0, 1024));
  c.worker_stale_after_s = static_cast<int>(o.integer_in("worker_stale_after_s", c.worker_stale_after_s, 1, 86400));
  c.worker_upload_limit_mb = static_cast<int>(o.integer_in("worker_upload_limit_mb", c.worker_upload_limit_mb, 1, 65536));
  c.checkpoint_every_s = o.number_or("checkpoint_every_s", c.checkpoint_every_s);
  if (auto sc = o.optional_object("soil_calibration")) {
    sc->only({"mode", "calibrate_at_depth_mm", "replicas", "sim_replicas", "soil_test_spheres", "soil_law"});
    auto& k = c.soil_calibration;
    k.mode = sc->string_or("mode", k.mode);
    if (k.mode != "auto" && k.mode != "off") sc->fail("mode", "must be \"auto\" or \"off\"");
    k.calibrate_at_depth_mm = sc->number_or("calibrate_at_depth_mm", k.calibrate_at_depth_mm);
    if (!(k.calibrate_at_depth_mm >= 0 && k.calibrate_at_depth_mm <= 2000))
      sc->fail("calibrate_at_depth_mm", "must be 0 (the middle depth with runs) ..2000");
    k.replicas = static_cast<int>(sc->integer_in("replicas", k.replicas, 1, 16));
    k.sim_replicas = static_cast<int>(sc->integer_in("sim_replicas", k.sim_replicas, 1, 16));
    k.soil_test_spheres = static_cast<int>(sc->integer_in("soil_test_spheres", k.soil_test_spheres, 0, 200000));
    if (k.soil_test_spheres > 0 && k.soil_test_spheres < 50) sc->fail("soil_test_spheres", "must be 0 (none) or at least 50");
    k.soil_law = sc->string_or("soil_law", k.soil_law);
    if (k.soil_law != "cohesive" && k.soil_law != "cemented")
      sc->fail("soil_law", "must be \"cohesive\" (contact cohesion, the default) or \"cemented\" (the cemented bond)");
  }
  if (auto x = o.optional_object("executor")) c.executor = ExecutorConfig::from_json(*x);
}

std::string StudyConfig::preset() const {
  if (!sim_preset.empty()) return sim_preset;
  if (!soil_calibration.automatic()) return "quick";
  return simlink::default_base_preset(simlink::parse_soil_law(soil_calibration.soil_law, "soil_calibration.soil_law"));
}

void StudyConfig::validate(const std::string& where) const {
  const auto& c = *this;
  auto bad = [&](const char* key, const std::string& what) { throw Error(where + ": field '" + key + "': " + what); };
  if (c.result_dir.empty()) bad("result_dir", "must not be empty");
  if (c.worker_threads < 0 || c.worker_threads > 1024) bad("worker_threads", "must be 0 (every core) ..1024");
  if (c.worker_stale_after_s < 1 || c.worker_stale_after_s > 86400) bad("worker_stale_after_s", "must be 1..86400");
  if (!(c.checkpoint_every_s > 0 && c.checkpoint_every_s <= 86400)) bad("checkpoint_every_s", "must be in (0, 86400]");
}

void StudyConfig::to_json(nlohmann::json& out) const {
  const auto& c = *this;
  out["queue_simulations"] = c.queue_simulations;
  out["sim_preset"] = c.preset();
  out["run_worker"] = c.run_worker;
  out["result_dir"] = c.result_dir;
  out["bed_cache_dir"] = c.bed_cache_dir;
  out["worker_threads"] = c.worker_threads;
  out["worker_stale_after_s"] = c.worker_stale_after_s;
  out["worker_upload_limit_mb"] = c.worker_upload_limit_mb;
  out["checkpoint_every_s"] = c.checkpoint_every_s;
  const auto& k = c.soil_calibration;
  out["soil_calibration"] = {{"mode", k.mode}, {"calibrate_at_depth_mm", k.calibrate_at_depth_mm}, {"replicas", k.replicas},
                             {"sim_replicas", k.sim_replicas}, {"soil_test_spheres", k.soil_test_spheres},
                             {"soil_law", k.soil_law}};
  out["executor"] = c.executor.to_json();
}

}  // namespace furrow::campaign
