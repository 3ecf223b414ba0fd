#pragma once
// A worker's job source over HTTP (docs/api.md, "Workers"): the daemon owns the queue and the
// result folder; this side claims pass jobs, downloads what a previous attempt left (its
// checkpoint, finished replicas, the preset file), beats with progress, uploads each new
// checkpoint and, at the end, the result files, and completes or fails the job under the
// claim's lease. A 409 from the daemon means the lease no longer holds the job.
#include <filesystem>
#include <optional>
#include <string>

#include "furrow/jobs/worker.hpp"
#include "furrow/web/http_client.hpp"

namespace furrow::web {

class HttpJobSource final : public jobs::JobSource {
 public:
  // `local_dir`: where the runner writes (the worker's --result-dir); downloads land there.
  // `only_job` (not 0): claim that job only (a batch system's job runs one furrow job).
  HttpJobSource(Endpoint daemon, std::string worker, std::filesystem::path local_dir, std::int64_t only_job = 0);
  std::optional<jobs::Job> claim() override;
  bool heartbeat(const jobs::Job& job, double progress, const std::string& checkpoint_path) override;
  bool complete(const jobs::Job& job, const jobs::RunnerResult& result) override;
  bool fail(const jobs::Job& job, const std::string& error) override;
  bool release(const jobs::Job& job) override;
  std::optional<jobs::JobState> state(const jobs::Job& job) override;
  std::string where() const override;

 private:
  // Uploads a local file of the job; false when the lease no longer holds it.
  bool upload(const jobs::Job& job, const std::filesystem::path& file);
  ClientResponse call(const std::string& method, const std::string& target, const nlohmann::json& body);

  Endpoint daemon_;
  std::string worker_;
  std::filesystem::path local_dir_;
  std::int64_t only_job_ = 0;
};

// The job a daemon's JSON describes (GET /api/jobs/{id}, a claim).
jobs::Job job_from_json(const nlohmann::json& j);

}  // namespace furrow::web
