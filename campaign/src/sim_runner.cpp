#include "furrow/campaign/sim_runner.hpp"

#include "furrow/campaign/follow_ups.hpp"

#include <fstream>
#include <memory>
#include <optional>
#include <system_error>

#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/campaign/soil_lab.hpp"

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/sim_result/result_check.hpp"

namespace furrow::campaign {
namespace {

// Every key in `patch` must name a key of `base` (recursively through objects that are in
// both), so that an override can only change a setting the preset has.
void check_patch_keys(const nlohmann::json& base, const nlohmann::json& patch, const std::string& path,
                      const std::string& where) {
  if (!patch.is_object()) throw Error(where + ": field '" + (path.empty() ? "overrides" : path) + "': must be an object");
  for (const auto& [key, value] : patch.items()) {
    const std::string at = path.empty() ? key : path + "." + key;
    if (!base.is_object() || !base.contains(key))
      throw Error(where + ": field 'overrides." + at + "': the preset has no setting '" + at + "'");
    if (value.is_object() && base.at(key).is_object()) check_patch_keys(base.at(key), value, at, where);
  }
}

bool is_file_name(const std::string& preset) {
  return preset.find('/') != std::string::npos || std::filesystem::path(preset).extension() == ".json";
}

}  // namespace

simlink::SimPreset job_preset(const jobs::Job& job) {
  const auto& p = job.params;
  const std::string where = "job " + std::to_string(job.id);
  const simlink::SimPreset preset = simlink::SimPreset::load(p.preset);
  // Relative paths inside the preset's JSON are relative to where the preset lives.
  const std::filesystem::path base_dir =
      is_file_name(p.preset) ? std::filesystem::absolute(p.preset).parent_path() : simlink::preset_dir();

  nlohmann::json j = preset.to_json();
  if (!p.tool.empty()) {
    const auto tool = std::filesystem::absolute(p.tool);
    if (tool.extension() == ".json") {
      j["tool"] = simlink::ToolSpec::from_json(read_json_file(tool), tool.string(), tool.parent_path()).to_json();
    } else {
      if (!std::filesystem::is_regular_file(tool)) throw Error(where + ": tool '" + p.tool + "': no such file");
      simlink::ToolSpec t = preset.tool;
      t.stl = tool;
      j["tool"] = t.to_json();
    }
  }
  if (!p.overrides.is_null() && !(p.overrides.is_object() && p.overrides.empty())) {
    check_patch_keys(j, p.overrides, "", where);
    j.merge_patch(p.overrides);
  }
  return simlink::SimPreset::from_json(j, where + " (preset '" + p.preset + "' with its tool and overrides)", base_dir);
}

simlink::SimRequest make_sim_request(const jobs::Job& job, const SimRunnerOptions& opts) {
  simlink::SimRequest req;
  req.depth_mm = job.params.depth_setpoint_mm;
  req.speed_mps = job.params.speed_setpoint_mps;
  req.preset = job_preset(job);
  req.out = jobs::result_file(opts.result_dir, job.id);
  req.bed_cache_dir = opts.bed_cache_dir;
  req.threads = opts.threads;
  req.checkpoint = jobs::checkpoint_file(opts.result_dir, job.id);
  req.checkpoint_every_s = opts.checkpoint_every_s;
  return req;
}

namespace {

// One replica of a pass job: resumed from its checkpoint when one is there (a checkpoint that
// cannot be read, or from another version of the job, starts it afresh). The replicas may run
// side by side: the job's fraction is run_replicas' (the request's progress, which reports
// them together through the job's), and each replica names its own checkpoints to the
// heartbeat (JobContext keeps every one until it is taken).
simlink::PassSummary run_one_replica(const jobs::Job& job, jobs::JobContext& ctx, const SimRunnerOptions& opts,
                                     simlink::SimRequest req) {
  const std::string checkpoint = req.checkpoint.string();
  bool passing = false;  // the pass itself has reported (bed stages come before a resume)
  const simlink::ProgressFn together = req.progress;
  // The simulation calls this outside its parallel regions, so JobStopped thrown by report()
  // (cancelled, taken back, or the worker stopping) and ReplicaAbandoned unwind through it.
  req.progress = [&, together](double fraction, const std::string& stage) {
    if (stage == "pass" || stage == "checkpoint") passing = true;
    if (together) together(fraction, stage);
    if (stage == "checkpoint") ctx.report(ctx.fraction(), checkpoint);
  };
  if (std::filesystem::is_regular_file(req.checkpoint)) req.resume_from = req.checkpoint;
  simlink::SimSummary summary;
  try {
    summary = simlink::run_subsoiler(req);
  } catch (const jobs::JobStopped&) {
    throw;
  } catch (const ReplicaAbandoned&) {
    throw;
  } catch (const std::exception& e) {
    if (req.resume_from.empty() || passing) throw;
    if (opts.on_note) opts.on_note(job, "cannot resume from " + req.resume_from.string() + " (" + e.what() + "); starting afresh");
    req.resume_from.clear();
    summary = simlink::run_subsoiler(req);
  }
  // The same check as a result uploaded by a worker over HTTP, before the queue believes it.
  simlink::check_pass_result(req.out, {req.depth_mm, req.speed_mps});
  std::error_code ec;
  std::filesystem::remove(req.checkpoint, ec);  // the result has everything now
  return summary;
}

// A replica an earlier attempt finished, read back (nullopt: none, or not a valid result of this
// pass). Its preset must be this request's too: result files are named by job id, and a job of
// another database (a demo run again on a fresh store over the same result directory) or of
// another soil has the same name.
std::optional<simlink::PassSummary> finished_replica(const simlink::SimRequest& rk) {
  if (!std::filesystem::is_regular_file(rk.out)) return std::nullopt;
  try {
    const simlink::PassResult r = simlink::check_pass_result(rk.out, {rk.depth_mm, rk.speed_mps});
    if (nlohmann::json::parse(r.preset_json) != rk.preset.to_json()) return std::nullopt;
    return r.summary(rk.out.string());
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable, or not a valid result of this pass: run it again
  }
}

jobs::RunnerResult run_pass_job(const jobs::Job& job, jobs::JobContext& ctx, const SimRunnerOptions& opts) {
  simlink::SimRequest base = make_sim_request(job, opts);
  if (!ctx.resume_from().empty() && !std::filesystem::is_regular_file(ctx.resume_from()) && opts.on_note)
    opts.on_note(job, "checkpoint " + ctx.resume_from() + " is gone; starting afresh");
  // The replicas' fraction together, one report at a time (run_replicas serialises them).
  base.progress = [&](double fraction, const std::string& stage) {
    if (opts.on_progress) opts.on_progress(job, fraction, stage);
    ctx.report(fraction);
  };
  ReplicaOptions ro;
  ro.concurrent = opts.concurrent_replicas;
  ro.finished = [](const simlink::SimRequest& rk, int) { return finished_replica(rk).has_value(); };
  const ReplicaSet set = run_replicas(
      base, job.params.replicas,
      [&](const simlink::SimRequest& rk, int) {
        // A replica an earlier attempt finished is read back, not run again.
        if (auto done = finished_replica(rk)) return *done;
        return run_one_replica(job, ctx, opts, rk);
      },
      ro);
  simlink::PassJobSummary summary = set.job_summary();
  summary.soil_model = job.params.soil_model;
  return {base.out.string(), summary.to_json()};
}


jobs::RunnerResult run_calibration_job(const jobs::Job& job, jobs::JobContext& ctx, const SimRunnerOptions& opts) {
  if (opts.db_path.empty()) throw Error("job " + std::to_string(job.id) + ": a calibration job needs the run store (no --db)");
  SoilCalibration c;
  c.db = opts.db_path;
  c.depth_mm = job.params.depth_setpoint_mm;
  if (job.params.speed_setpoint_mps > 0) c.speed_mps = job.params.speed_setpoint_mps;
  c.base_preset = job.params.preset;
  c.replicas = job.params.replicas;
  // The soil law is the job's (its overrides, so two laws are two jobs); without one, the default.
  const std::string law_name = simlink::soil_law_name(simlink::kDefaultSoilLaw);
  c.law = simlink::parse_soil_law(job.params.overrides.is_object() ? job.params.overrides.value("soil_law", law_name) : law_name,
                                  "job " + std::to_string(job.id) + ": soil_law");
  c.out_dir = jobs::calibration_dir(opts.result_dir, job.id);
  c.bed_cache_dir = opts.bed_cache_dir;
  c.threads = opts.threads;
  const auto progress_file = jobs::calibration_progress_file(opts.result_dir, job.id);
  // The start and the trials an earlier attempt finished: the search starts where it did and
  // retraces them instead of running them.
  if (std::filesystem::is_regular_file(progress_file)) {
    try {
      const nlohmann::json saved = read_json_file(progress_file);  // kept alive through the loop
      for (const auto& t : saved.at("trials")) c.known.push_back(simlink::StrengthTrial::from_json(t));
      if (saved.contains("start")) c.start = CalibrationStart::from_json(saved.at("start"));
      if (opts.on_note) opts.on_note(job, "resuming the calibration after " + std::to_string(c.known.size()) + " trials");
    } catch (const std::exception& e) {
      if (opts.on_note) opts.on_note(job, progress_file.string() + ": " + e.what() + "; starting the calibration afresh");
      c.known.clear();
      c.start.reset();
    }
  }
  struct Saved {
    nlohmann::json start, trials = nlohmann::json::array();
  };
  auto saved = std::make_shared<Saved>();
  for (const auto& t : c.known) saved->trials.push_back(t.to_json());
  auto save = [saved, progress_file] {
    const auto tmp = progress_file.string() + ".tmp";
    {
      std::ofstream f(tmp);
      nlohmann::json j{{"trials", saved->trials}};
      if (!saved->start.is_null()) j["start"] = saved->start;
      f << j.dump(1) << "\n";
    }
    std::filesystem::rename(tmp, progress_file);
  };
  c.on_start = [saved, save](const CalibrationStart& s) {
    saved->start = s.to_json();
    save();
  };
  c.on_trial = [saved, save](const simlink::StrengthTrial& t, int) {
    saved->trials.push_back(t.to_json());
    save();
  };
  c.progress = [&](double fraction, const std::string& stage) {
    if (opts.on_progress) opts.on_progress(job, fraction, stage);
    ctx.report(fraction, progress_file.string());
  };
  const store::SoilModel m = calibrate_soil(c);
  std::error_code ec;
  std::filesystem::remove(progress_file, ec);
  nlohmann::json summary = m.to_json();
  summary.erase("preset");
  return {m.preset_path, summary};
}

// A soil test job: the test runs as from the terminal, recorded in the run store; no
// checkpoint (a test is minutes; a killed one starts again).
jobs::RunnerResult run_soil_test_job(const jobs::Job& job, jobs::JobContext& ctx, const SimRunnerOptions& opts) {
  const auto& o = job.params.overrides;
  SoilLabRun r;
  r.test = o.is_object() ? o.value("test", "triaxial") : "triaxial";
  r.spec = o.is_object() && o.contains("spec") ? o.at("spec") : nlohmann::json::object();
  r.preset = job.params.preset;
  r.soil = job.params.soil_model;
  r.db = opts.db_path;
  r.threads = opts.threads;
  const auto stem = jobs::soil_test_stem(opts.result_dir, job.id, r.test);
  r.out_h5 = stem.string() + ".h5";
  r.svg = stem.string() + ".svg";
  r.progress = [&](double fraction, const std::string& stage) {
    if (opts.on_progress) opts.on_progress(job, fraction, stage);
    ctx.report(fraction, "");
  };
  const SoilLabOutcome out = run_soil_lab(r);
  nlohmann::json summary = {{"test", r.test}, {"soil", r.soil.empty() ? out.summary.value("preset", "") : r.soil},
                            {"mohr_coulomb", out.summary.at("mohr_coulomb")},
                            {"mohr_coulomb_residual", out.summary.at("mohr_coulomb_residual")}, {"sample", out.summary.at("sample")},
                            {"soil_test_id", out.record_id}};
  return {r.out_h5.string(), summary};
}

// A calibration's follow-ups: the model's simulations at every depth and its laboratory test.
void after_calibration(const jobs::Job& job, const jobs::RunnerResult& r, const SimRunnerOptions& opts) {
  store::RunStore st(opts.db_path);
  const std::string name = r.summary.value("name", "");
  const auto m = store::SoilModels(st.db()).by_name(name);
  if (!m) throw Error("job " + std::to_string(job.id) + ": the calibrated model '" + name + "' is not in the store");
  queue_model_work(st, *m, opts.sim_replicas, opts.soil_test_spheres);
}

using KindRunFn = jobs::RunnerResult (*)(const jobs::Job&, jobs::JobContext&, const SimRunnerOptions&);
using FollowUpFn = void (*)(const jobs::Job&, const jobs::RunnerResult&, const SimRunnerOptions&);
// Every kind of job: what runs it and what it queues when it is done (follow_ups.hpp; a field
// run's own follow-ups are there too). A new kind is one row here and its name in jobs::JobKind.
struct KindWay {
  jobs::JobKind kind;
  KindRunFn run;
  FollowUpFn follow_ups;  // null: none
};
constexpr KindWay kKindWays[] = {
    {jobs::JobKind::pass, run_pass_job, nullptr},
    {jobs::JobKind::calibration, run_calibration_job, after_calibration},
    {jobs::JobKind::soil_test, run_soil_test_job, nullptr},
};

}  // namespace

jobs::JobRunner make_sim_runner(SimRunnerOptions opts) {
  opts.result_dir = std::filesystem::absolute(opts.result_dir);
  if (!opts.bed_cache_dir.empty()) opts.bed_cache_dir = std::filesystem::absolute(opts.bed_cache_dir);
  if (!opts.db_path.empty()) opts.db_path = std::filesystem::absolute(opts.db_path);
  return [opts](const jobs::Job& job, jobs::JobContext& ctx) -> jobs::RunnerResult {
    std::filesystem::create_directories(opts.result_dir);
    for (const auto& way : kKindWays)
      if (way.kind == job.params.kind) {
        jobs::RunnerResult r = way.run(job, ctx, opts);
        if (way.follow_ups) way.follow_ups(job, r, opts);
        return r;
      }
    throw Error("job " + std::to_string(job.id) + ": no runner for its kind '" + jobs::job_kind_name(job.params.kind) + "'");
  };
}

}  // namespace furrow::campaign
