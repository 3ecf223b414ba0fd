#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/campaign/sim_worker.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <mutex>

#include "furrow/web/job_client.hpp"

namespace furrow::campaign {
namespace {

using Clock = std::chrono::steady_clock;

// What the log lines need to remember about the job in hand (one at a time).
struct LogState {
  std::mutex m;
  std::FILE* out = stdout;
  std::string prefix;
  double every_s = 5;
  Clock::time_point started{}, last_line{};
  std::string last_stage;
  nlohmann::json summary;

  void line(const std::string& s) {
    std::lock_guard lk(m);
    std::fprintf(out, "%s%s\n", prefix.c_str(), s.c_str());
    std::fflush(out);
  }
};

std::string describe(const jobs::Job& j) {
  char buf[320];
  if (j.params.is_soil_test()) {
    const auto& o = j.params.overrides;
    std::snprintf(buf, sizeof buf, "soil test (%s) of %s", o.is_object() ? o.value("test", "triaxial").c_str() : "triaxial",
                  (j.params.soil_model.empty() ? j.params.preset : j.params.soil_model).c_str());
    return buf;
  }
  // A soil model's preset is a file path; its name says which soil it is.
  const bool model = !j.params.soil_model.empty();
  std::snprintf(buf, sizeof buf, "%s%.0f mm, %.2f m/s, %s %s", j.params.is_calibration() ? "calibration at " : "",
                j.params.depth_setpoint_mm, j.params.speed_setpoint_mps, model ? "soil model" : "preset",
                (model ? j.params.soil_model : j.params.preset).c_str());
  std::string s = buf;
  if (j.params.replicas > 1) s += ", " + std::to_string(j.params.replicas) + " replicas";
  if (!j.params.tool.empty()) s += ", tool " + j.params.tool;
  if (j.params.overrides.is_object() && !j.params.overrides.empty()) s += ", overrides " + j.params.overrides.dump();
  return s;
}

std::string seconds_since(Clock::time_point t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", std::chrono::duration<double>(Clock::now() - t).count());
  return buf;
}

}  // namespace

jobs::Worker make_sim_worker(SimWorkerSetup setup) {
  auto log = std::make_shared<LogState>();
  log->out = setup.log;
  log->prefix = setup.prefix;
  log->every_s = setup.progress_every_s;

  SimRunnerOptions ro = setup.runner;
  ro.on_progress = [log](const jobs::Job& j, double fraction, const std::string& stage) {
    const auto now = Clock::now();
    {
      std::lock_guard lk(log->m);
      // A new stage gets a line at once; a checkpoint is not a new stage (it alternates with
      // "pass"), it only shows on a timed line.
      const bool new_stage = stage != "checkpoint" && stage != log->last_stage;
      if (!new_stage && std::chrono::duration<double>(now - log->last_line).count() < log->every_s) return;
      if (stage != "checkpoint") log->last_stage = stage;
      log->last_line = now;
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "job %lld %5.1f%% %s", static_cast<long long>(j.id), 100.0 * fraction, stage.c_str());
    log->line(buf);
  };
  ro.on_note = [log](const jobs::Job& j, const std::string& note) {
    log->line("job " + std::to_string(j.id) + ": " + note);
  };
  auto inner = make_sim_runner(ro);
  // Keeps the summary for the "done" line.
  jobs::JobRunner runner = [inner, log](const jobs::Job& j, jobs::JobContext& ctx) {
    auto r = inner(j, ctx);
    std::lock_guard lk(log->m);
    log->summary = r.summary;
    return r;
  };

  jobs::WorkerOptions wo;
  wo.stale_after = setup.stale_after;
  // Several beats inside the stale window, so that one slow write does not lose the job.
  wo.heartbeat_interval = std::min<std::chrono::milliseconds>(std::chrono::milliseconds(1000), setup.stale_after / 3);
  wo.poll_interval = std::chrono::milliseconds(500);
  wo.result_dir = ro.result_dir;
  wo.kinds = setup.kinds;
  wo.only_job = setup.only_job;
  wo.events.started = [log](const jobs::Job& j) {
    {
      std::lock_guard lk(log->m);
      log->started = log->last_line = Clock::now();
      log->last_stage.clear();
      log->summary = nullptr;
    }
    std::string s = "job " + std::to_string(j.id) + " started: " + describe(j) + " (attempt " + std::to_string(j.attempts) + ")";
    if (!j.checkpoint_path.empty()) s += ", checkpoint " + j.checkpoint_path;
    log->line(s);
  };
  wo.events.finished = [log](const jobs::Job& j, const std::string& outcome, const std::string& detail) {
    std::string s = "job " + std::to_string(j.id) + " " + outcome;
    nlohmann::json summary;
    Clock::time_point started;
    {
      std::lock_guard lk(log->m);
      summary = log->summary;
      started = log->started;
    }
    s += " after " + seconds_since(started);
    if (outcome == "done") {
      if (const auto pass = simlink::PassJobSummary::try_from_json(summary)) {
        char buf[64];
        std::snprintf(buf, sizeof buf, ": steady draft %.0f N", pass->first.steady_mean_n);
        s += buf;
      }
      s += ", " + detail;
    } else if (outcome == "released") {
      s += ": queued again" + (detail.empty() ? std::string() : " (" + detail + ")");
    } else if (outcome == "lost") {
      s += ": another worker took it back";
    } else if (!detail.empty()) {
      s += ": " + detail;
    }
    log->line(s);
  };
  const std::string name = setup.name.empty() ? jobs::default_worker_name() : setup.name;
  if (!setup.url.empty()) {
    auto ep = web::Endpoint::parse(setup.url);
    ep.token = setup.token;
    return jobs::Worker([ep, name, dir = ro.result_dir, only = setup.only_job] {
      return std::make_unique<web::HttpJobSource>(ep, name, dir, only);
    }, name,
                        std::move(runner), wo);
  }
  return jobs::Worker(setup.db, name, std::move(runner), wo);
}

SimWorkerSetup serve_worker_setup(const StudyConfig& cfg, const std::string& database) {
  SimWorkerSetup s;
  s.db = database;
  s.runner.result_dir = cfg.result_dir;
  s.runner.bed_cache_dir = cfg.bed_cache_dir;
  s.runner.threads = cfg.worker_threads;
  s.runner.checkpoint_every_s = cfg.checkpoint_every_s;
  s.runner.db_path = database;
  s.runner.sim_replicas = cfg.soil_calibration.sim_replicas;
  s.runner.soil_test_spheres = cfg.soil_calibration.soil_test_spheres;
  s.stale_after = std::chrono::seconds(cfg.worker_stale_after_s);
  if (cfg.executor.slurm()) s.kinds = jobs::KindFilter::all_but(jobs::JobKind::pass);  // the passes go to Slurm
  s.log = stderr;
  s.prefix = "furrow serve: worker: ";
  return s;
}

BackgroundWorker::BackgroundWorker(SimWorkerSetup setup, int nice) {
  auto w = std::make_shared<jobs::Worker>(make_sim_worker(std::move(setup)));
  thread_ = std::thread([this, w, nice] {
    // Linux: the nice value is per thread, and threads created from this one inherit it.
    if (nice != 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice) != 0)
      std::fprintf(stderr, "furrow: worker: cannot lower its priority; running at the daemon's\n");
    w->run(stop_);
  });
}

void BackgroundWorker::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace furrow::campaign
