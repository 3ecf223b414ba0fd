#include "sim_runner.hpp"

#include <system_error>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"

namespace furrow::app {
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

std::filesystem::path result_file(const std::filesystem::path& dir, std::int64_t id) {
  return dir / ("job-" + std::to_string(id) + ".h5");
}

std::filesystem::path checkpoint_file(const std::filesystem::path& dir, std::int64_t id) {
  return dir / ("job-" + std::to_string(id) + ".ckpt.h5");
}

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
  req.out = result_file(opts.result_dir, job.id);
  req.bed_cache_dir = opts.bed_cache_dir;
  req.threads = opts.threads;
  req.checkpoint = checkpoint_file(opts.result_dir, job.id);
  req.checkpoint_every_s = opts.checkpoint_every_s;
  return req;
}

jobs::JobRunner make_sim_runner(SimRunnerOptions opts) {
  opts.result_dir = std::filesystem::absolute(opts.result_dir);
  if (!opts.bed_cache_dir.empty()) opts.bed_cache_dir = std::filesystem::absolute(opts.bed_cache_dir);
  return [opts](const jobs::Job& job, jobs::JobContext& ctx) -> jobs::RunnerResult {
    std::filesystem::create_directories(opts.result_dir);
    simlink::SimRequest req = make_sim_request(job, opts);
    const std::string checkpoint = req.checkpoint.string();
    bool passing = false;  // the pass itself has reported (bed stages come before a resume)
    // The simulation calls this outside its parallel regions, so JobStopped thrown by
    // report() (cancelled, taken back, or the worker stopping) unwinds through it cleanly.
    req.progress = [&](double fraction, const std::string& stage) {
      if (stage == "pass" || stage == "checkpoint") passing = true;
      if (opts.on_progress) opts.on_progress(job, fraction, stage);
      ctx.report(fraction, stage == "checkpoint" ? checkpoint : "");
    };
    auto note = [&](const std::string& s) {
      if (opts.on_note) opts.on_note(job, s);
    };
    if (!ctx.resume_from().empty()) {
      if (std::filesystem::is_regular_file(ctx.resume_from())) req.resume_from = ctx.resume_from();
      else note("checkpoint " + ctx.resume_from() + " is gone; starting afresh");
    }

    simlink::SimSummary summary;
    try {
      summary = simlink::run_subsoiler(req);
    } catch (const jobs::JobStopped&) {
      throw;
    } catch (const std::exception& e) {
      // A checkpoint that cannot be read, or from another version of the job, fails before the
      // pass reports anything: run again from the start rather than fail the job.
      if (req.resume_from.empty() || passing) throw;
      note("cannot resume from " + req.resume_from.string() + " (" + e.what() + "); starting afresh");
      req.resume_from.clear();
      summary = simlink::run_subsoiler(req);
    }
    std::error_code ec;
    std::filesystem::remove(req.checkpoint, ec);  // the result has everything now
    return {req.out.string(), summary.to_json()};
  };
}

}  // namespace furrow::app
