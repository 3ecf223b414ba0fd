#pragma once
// The simulation queue's endpoints and the per-depth view (docs/api.md).
#include <chrono>
#include <filesystem>
#include <functional>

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
  // Checks an uploaded file (a result of the job's depth and speed, or a checkpoint) before it
  // is kept, throwing furrow::Error with what is wrong. Empty: in this process
  // (simlink::check_pass_result); the daemon runs `furrow check-result` in a child instead, so
  // that a file that breaks the HDF5 library breaks only the child.
  std::function<void(const std::filesystem::path& file, double depth_mm, double speed_mps, bool checkpoint)> check_file;
};
void add_worker_routes(Router& router, store::RunStore& store, const WorkerApiOptions& options);

// A WorkerApiOptions::check_file that runs `EXE check-result FILE ...` (the furrow binary's
// cmd_check_result.cpp) in a child process with limits (common/sandbox.hpp): its error when it
// refuses the file, or "the check of it ended with signal 11 (...)" when the child dies.
std::function<void(const std::filesystem::path&, double, double, bool)> checker_in_child(std::filesystem::path exe);

// Field runs at one depth set-point, their mean and spread, and the simulation there.
nlohmann::json depth_summary(store::RunStore& store, double depth_setpoint_mm);

}  // namespace furrow::web
