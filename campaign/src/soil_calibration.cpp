#include "furrow/campaign/soil_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "furrow/common/error.hpp"
#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/hash.hpp"
#include "furrow/simlink/result_check.hpp"

namespace furrow::campaign {
namespace {

constexpr double kSameDepthMm = 0.5;  // set-points this close are one depth (as the report)

std::string mm(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", d);
  return buf;
}

}  // namespace

std::vector<double> depths_with_runs(store::RunStore& st) {
  std::vector<double> all;
  for (const auto& r : st.list_runs())
    if (r.state == store::RunState::complete && r.summary.mean_draft_n) all.push_back(r.info.depth_setpoint_mm);
  std::sort(all.begin(), all.end());
  std::vector<double> out;
  for (double d : all)
    if (out.empty() || std::abs(out.back() - d) > kSameDepthMm) out.push_back(d);
  return out;
}

std::optional<double> middle_depth(const std::vector<double>& depths) {
  if (depths.empty()) return std::nullopt;
  return depths[(depths.size() - 1) / 2];
}

FieldTarget field_target(store::RunStore& st, double depth_mm, std::optional<double> speed_mps) {
  FieldTarget t;
  t.depth_mm = depth_mm;
  std::vector<double> means;
  double speed = 0;
  for (const auto& r : st.list_runs()) {
    if (r.state != store::RunState::complete || !r.summary.mean_draft_n) continue;
    if (std::abs(r.info.depth_setpoint_mm - depth_mm) > kSameDepthMm) continue;
    if (speed_mps && std::abs(r.info.speed_setpoint_mps - *speed_mps) > 0.005) continue;
    means.push_back(*r.summary.mean_draft_n);
    t.run_ids.push_back(r.id);
    speed += r.info.speed_setpoint_mps;
  }
  if (means.empty()) {
    std::string have;
    for (double d : depths_with_runs(st)) have += (have.empty() ? "" : ", ") + mm(d) + " mm";
    throw Error(st.db().path() + ": no complete field runs at " + mm(depth_mm) + " mm" +
                (speed_mps ? " and " + mm(*speed_mps) + " m/s" : "") + " to calibrate against (" +
                (have.empty() ? "no depth has complete runs" : "depths with complete runs: " + have) + ")");
  }
  const auto ms = analysis::mean_and_sd(means);
  t.mean_n = ms.mean;
  t.sd_n = ms.sd;
  t.speed_mps = speed / double(means.size());
  return t;
}

std::filesystem::path default_soil_dir(const std::filesystem::path& db) {
  auto p = std::filesystem::absolute(db);
  return p.parent_path() / (p.filename().string() + ".soils");
}

std::filesystem::path replica_file(const std::filesystem::path& out, int k) {
  if (k == 0) return out;
  // job-5.h5 -> job-5-r2.h5 and job-5.ckpt.h5 -> job-5-r2.ckpt.h5 (jobs/job_files.hpp): the
  // replica's number goes before the whole suffix, so a checkpoint keeps its name's kind.
  const std::string name = out.filename().string();
  const std::size_t cut = name.size() >= 8 && name.compare(name.size() - 8, 8, ".ckpt.h5") == 0
                              ? name.size() - 8
                              : name.size() - out.extension().string().size();
  auto p = out;
  p.replace_filename(name.substr(0, cut) + "-r" + std::to_string(k + 1) + name.substr(cut));
  return p;
}

simlink::SimRequest replica_request(const simlink::SimRequest& base, int k) {
  simlink::SimRequest r = base;
  // Replica k: the bed of seed + k / 2, mirrored along the travel for odd k. Two replicas share
  // one settled bed (met from either end); more need more beds.
  r.preset.bed.seed = base.preset.bed.seed + std::uint64_t(k / 2);
  r.preset.mirror_bed_along_travel = base.preset.mirror_bed_along_travel != (k % 2 == 1);
  r.out = replica_file(base.out, k);
  if (!base.checkpoint.empty()) r.checkpoint = replica_file(base.checkpoint, k);
  if (!base.resume_from.empty()) r.resume_from = replica_file(base.resume_from, k);
  return r;
}

nlohmann::json ReplicaSet::job_summary() const { return simlink::replica_job_summary(passes); }

ReplicaSet run_replicas(const simlink::SimRequest& base, int replicas, const ReplicaRunner& run_one) {
  if (replicas < 1) throw Error("replicas: must be >= 1");
  ReplicaSet set;
  for (int k = 0; k < replicas; ++k) {
    simlink::SimRequest r = replica_request(base, k);
    if (run_one) {
      set.passes.push_back(run_one(r, k));
    } else {
      if (base.progress)
        r.progress = [&base, k, replicas](double f, const std::string& stage) {
          base.progress((double(k) + f) / double(replicas), stage);
        };
      set.passes.push_back(simlink::run_subsoiler(r).to_json());
    }
    set.passes.back()["file"] = r.out.string();
  }
  std::vector<double> means;
  for (const auto& p : set.passes)
    means.push_back(p.at("steady_mean_n").get<double>()), set.levels_off = set.levels_off && p.at("levels_off").get<bool>();
  const auto ms = analysis::mean_and_sd(means);
  set.mean_n = ms.mean;
  set.spread_n = ms.sd;
  return set;
}

store::SoilModel calibrate_soil(const SoilCalibration& c) {
  store::RunStore st(c.db);
  const FieldTarget target = field_target(st, c.depth_mm, c.speed_mps);
  const simlink::SimPreset base = simlink::SimPreset::load(c.base_preset);
  simlink::CalibrationSettings cs = c.settings;
  cs.target_n = target.mean_n;
  const auto dir = c.out_dir.empty() ? default_soil_dir(c.db) : c.out_dir;
  std::filesystem::create_directories(dir);
  const double budget = double(cs.max_trials);
  auto run_trial = [&](double strength, int k) {
    simlink::SimRequest rq;
    rq.depth_mm = target.depth_mm;
    rq.speed_mps = target.speed_mps;
    rq.preset = simlink::cemented_preset(base, strength);
    char name[96];
    std::snprintf(name, sizeof name, "calibration-%gmm-trial%d-%.4g.h5", target.depth_mm, k + 1, strength);
    rq.out = dir / name;
    rq.bed_cache_dir = c.bed_cache_dir;
    rq.threads = c.threads;
    rq.progress_bar = c.progress_bar;
    char stage[96];
    std::snprintf(stage, sizeof stage, "trial %d: %.3g Pa", k + 1, strength);
    const std::string stage_name = stage;
    if (c.progress) {
      c.progress(double(k) / budget, stage_name);
      // The bed's stages are worth naming (the first trial may settle a bed for minutes).
      rq.progress = [&c, k, budget, stage_name](double f, const std::string& stage) {
        c.progress((double(k) + f) / budget, stage.rfind("bed:", 0) == 0 ? stage_name + ", " + stage : stage_name);
      };
    }
    if (c.progress_bar) std::fprintf(stderr, "calibration %s (target %.0f N)\n", stage, target.mean_n);
    const ReplicaSet set = run_replicas(rq, c.replicas);
    simlink::StrengthTrial t;
    t.strength_pa = strength;
    for (const auto& p : set.passes) {
      t.replica_means_n.push_back(p.at("steady_mean_n").get<double>());
      t.replica_levels_off.push_back(p.at("levels_off").get<bool>());
      t.replica_sems_n.push_back(p.at("steady_sem_n").get<double>());
      t.wall_time_s += p.at("wall_time_s").get<double>();
      t.result_files.push_back(p.at("file").get<std::string>());
    }
    t.summarise();
    if (c.progress_bar)
      std::fprintf(stderr, "calibration %s -> %.0f N (sd %.0f N over %d beds)%s; target %.0f N\n", stage, t.mean_n, t.spread_n,
                   c.replicas, t.levels_off() ? "" : ", does not level off", target.mean_n);
    return t;
  };
  const simlink::CalibrationResult r = simlink::calibrate_strength(cs, run_trial, c.known, c.on_trial);

  store::SoilModel m;
  const simlink::SimPreset calibrated = simlink::cemented_preset(base, r.strength_pa);
  m.preset = calibrated.to_json();
  m.preset_hash = fnv1a_hex(m.preset.dump());
  m.name = calibrated.name + "-" + m.preset_hash.substr(0, 8);
  m.preset["name"] = m.name;
  m.preset["description"] = calibrated.description + " Calibrated at " + mm(target.depth_mm) + " mm against " +
                            std::to_string(target.run_ids.size()) + " field runs (" + mm(std::round(target.mean_n)) + " N).";
  m.base_preset = base.name;
  m.preset_path = (dir / (m.name + ".json")).string();
  {
    std::ofstream f(m.preset_path);
    f << m.preset.dump(2) << "\n";
    if (!f) throw Error(m.preset_path + ": cannot write the calibrated preset");
  }
  m.depth_setpoint_mm = target.depth_mm;
  m.speed_setpoint_mps = target.speed_mps;
  m.target_n = target.mean_n;
  m.run_ids = target.run_ids;
  m.strength_pa = r.strength_pa;
  m.converged = r.converged;
  m.calibration = r.to_json();
  m.calibration["settings"] = cs.to_json();
  m.calibration["replicas"] = c.replicas;
  m.calibration["field_sd_n"] = target.sd_n;
  store::SoilModels models(st.db());
  if (auto same = models.by_name(m.name)) return *same;  // the same calibration again: the same model
  m.id = models.add(m);
  return m;
}

}  // namespace furrow::campaign
