#pragma once
// The simulation queue's endpoints and the per-depth view (docs/api.md).
#include <chrono>
#include <filesystem>

#include "furrow/store/run_store.hpp"
#include "furrow/web/http_server.hpp"

namespace furrow::jobs {
struct Job;
}

namespace furrow::web {

void add_jobs_routes(Router& router, store::RunStore& store);

// A job as the API shows it to any client: its `worker` is the holder's name, never the lease
// (name#secret) that fences the holder's calls, so no other client can act as the holder.
nlohmann::json public_job_json(const jobs::Job& job);

// Workers over HTTP: claim, heartbeat, file upload and download, complete, fail, release
// (docs/api.md, "Workers"); results and checkpoints are kept in result_dir.
struct WorkerApiOptions {
  std::filesystem::path result_dir = "results";
  std::size_t upload_limit_bytes = std::size_t(1) << 30;
  std::chrono::seconds stale_after{15};
};
void add_worker_routes(Router& router, store::RunStore& store, const WorkerApiOptions& options);

// Field runs at one depth set-point, their mean and spread, and the simulation there.
nlohmann::json depth_summary(store::RunStore& store, double depth_setpoint_mm);

}  // namespace furrow::web
