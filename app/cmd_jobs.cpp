// furrow jobs [cancel N | retry N]: the simulation queue from a terminal.
#include <cstdio>

#include "commands.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::app {

void register_jobs(CLI::App& app) {
  auto* cmd = app.add_subcommand("jobs", "List, cancel or retry simulation jobs");
  auto db = std::make_shared<std::string>("furrow.db");
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--db", *db, "SQLite database")->capture_default_str();
  cmd->add_flag("--json", *json, "JSON instead of a table");
  auto id = std::make_shared<long long>(0);
  auto* cancel = cmd->add_subcommand("cancel", "Cancel a queued or running job");
  cancel->add_option("JOB", *id, "Job id")->required();
  auto* retry = cmd->add_subcommand("retry", "Queue a failed or cancelled job again");
  retry->add_option("JOB", *id, "Job id")->required();
  // --db and --json before the action or after it (`jobs cancel --db DB N`): passed on to `jobs`.
  cancel->fallthrough();
  retry->fallthrough();
  cmd->callback([=] {
    store::RunStore st(*db);
    jobs::JobQueue q(st.db());
    if (cancel->parsed() || retry->parsed()) {
      const auto j = cancel->parsed() ? q.cancel(*id) : q.retry(*id);
      std::printf("%s\n", *json ? j.to_json().dump(2).c_str() : ("job " + std::to_string(j.id) + ": " + jobs::job_state_name(j.state)).c_str());
      return;
    }
    const auto all = q.list();
    if (*json) {
      nlohmann::json arr = nlohmann::json::array();
      for (const auto& j : all) arr.push_back(j.to_json());
      std::printf("%s\n", arr.dump(2).c_str());
      return;
    }
    std::printf("%4s  %-11s %-9s %8s %6s %-24s %3s %7s %4s  %s\n", "id", "kind", "state", "depth_mm", "speed", "preset / soil model",
                "rep", "percent", "try", "worker / error");
    for (const auto& j : all) {
      // A soil model's preset is a long path: its model's name says the same.
      const std::string preset = !j.params.soil_model.empty() ? j.params.soil_model : j.params.preset;
      std::printf("%4lld  %-11s %-9s %8.0f %6.2f %-24s %3d %6.1f%% %4d  %s\n", static_cast<long long>(j.id),
                  jobs::job_kind_name(j.params.kind), jobs::job_state_name(j.state), j.params.depth_setpoint_mm, j.params.speed_setpoint_mps,
                  preset.c_str(), j.params.replicas, 100 * j.progress, j.attempts,
                  (!j.error.empty() ? j.error : j.worker + (j.executor_job.empty() ? "" : " (" + j.executor_job + ")")).c_str());
    }
  });
}

}  // namespace furrow::app
