#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/web/job_client.hpp"

#include <cctype>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "furrow/common/error.hpp"
#include "furrow/common/text.hpp"
#include "furrow/jobs/job_files.hpp"

namespace furrow::web {

namespace fs = std::filesystem;

jobs::Job job_from_json(const nlohmann::json& j) {
  auto text = [&](const char* k) { return j.contains(k) && j[k].is_string() ? j[k].get<std::string>() : std::string(); };
  jobs::Job job;
  job.id = j.at("id").get<std::int64_t>();
  job.params = jobs::SimParams::from_json(j.at("params"));
  job.params_hash = text("params_hash");
  job.state = jobs::job_state_from_name(j.at("state").get<std::string>());
  job.progress = j.value("progress", 0.0);
  job.created_at = text("created_at");
  job.started_at = text("started_at");
  job.finished_at = text("finished_at");
  job.attempts = j.value("attempts", 0);
  job.completions = j.value("completions", 0);
  job.worker = text("worker");
  job.cancel_requested = j.value("cancel_requested", false);
  job.checkpoint_path = text("checkpoint_path");
  job.result_path = text("result_path");
  job.summary = j.contains("summary") ? j["summary"] : nlohmann::json(nullptr);
  job.error = text("error");
  return job;
}

HttpJobSource::HttpJobSource(Endpoint daemon, std::string worker, fs::path local_dir, std::int64_t only_job)
    : daemon_(std::move(daemon)), worker_(std::move(worker)), local_dir_(fs::absolute(local_dir)), only_job_(only_job) {}

std::string HttpJobSource::where() const { return "http://" + daemon_.host + ":" + std::to_string(daemon_.port); }

ClientResponse HttpJobSource::call(const std::string& method, const std::string& target, const nlohmann::json& body) {
  auto r = http_request(daemon_, method, target, body.is_null() ? "" : body.dump(), std::chrono::seconds(60));
  if (r.status == 401 || r.status == 403) throw Error(where() + target + ": HTTP " + std::to_string(r.status) + " (token?): " + r.body);
  return r;
}

namespace {
std::string error_of(const ClientResponse& r) {
  const auto j = nlohmann::json::parse(r.body, nullptr, false);
  // The daemon's text, quoted in a message: its control bytes written out.
  return printable_text(j.is_object() && j.contains("error") && j["error"].is_string() ? j["error"].get<std::string>() : r.body.substr(0, 200));
}
// Writes beside and renames, as the daemon does: the runner never reads half a checkpoint.
void write_atomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".download";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out) throw Error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}
}  // namespace

namespace {
// "job-ID": what every file of the job is named from (the result's name without ".h5").
std::string job_stem(std::int64_t id) {
  const std::string result = jobs::replica_file_name(id);
  return result.substr(0, result.size() - 3);
}
// What is wrong with a claim's `files` and `preset_json` for job `id` (empty: nothing). Every
// name must be one of the job's own: the worker writes each under its folder, so "../x" or
// "/etc/x" would land outside it and another job's name would be read back as this one's.
std::string claim_fault(const nlohmann::json& j, std::int64_t id) {
  if (!j.contains("files") || !j["files"].is_array()) return "'files' is not a list";
  for (const auto& f : j["files"]) {
    if (!f.is_string()) return "'files' holds " + printable_text(f.dump().substr(0, 80)) + ", not a file name";
    const std::string n = f.get<std::string>();
    if (!jobs::is_job_file(id, n))
      return "'files' names '" + printable_text(n.substr(0, 200)) + "', which is not a file of job " + std::to_string(id);
  }
  if (j.contains("preset_json") && !j["preset_json"].is_null() && !j["preset_json"].is_object())
    return "'preset_json' is " + std::string(j["preset_json"].type_name()) + ", not an object";
  return "";
}
}  // namespace

std::optional<jobs::Job> HttpJobSource::claim() {
  nlohmann::json body{{"worker", worker_}};
  if (only_job_) body["job"] = only_job_;
  const auto r = call("POST", "/api/jobs/claim", body);
  if (r.status == 204) return std::nullopt;
  if (r.status != 200) throw Error(where() + "/api/jobs/claim: HTTP " + std::to_string(r.status) + ": " + error_of(r));
  const auto j = nlohmann::json::parse(r.body);
  jobs::Job job = job_from_json(j.at("job"));
  job.worker = j.at("lease").get<std::string>();
  if (const std::string fault = claim_fault(j, job.id); !fault.empty()) {
    // Nothing is written or removed; the job goes back to the daemon at once rather than when
    // its heartbeat goes stale.
    std::string released = "released";
    try {
      if (!release(job)) released = "its release refused";
    } catch (const std::exception& e) {
      released = "its release failed: " + printable_text(e.what());
    }
    throw Error(where() + "/api/jobs/claim: job " + std::to_string(job.id) + ": " + fault + "; nothing written, the job " +
                released);
  }
  fs::create_directories(local_dir_);
  // What this folder holds of a job with that id is not to be trusted: it may be another
  // daemon's job of the same number, or an attempt the daemon has since taken back. The runner
  // reads back finished replicas and resumes from checkpoints it finds, so only what the daemon
  // offers may be there.
  const std::string stem = job_stem(job.id);
  for (const auto& e : fs::directory_iterator(local_dir_)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(stem, 0) == 0 && (n.size() == stem.size() || n[stem.size()] == '.' || n[stem.size()] == '-'))
      fs::remove_all(e.path());
  }
  // (The lease goes into queries percent-encoded: it holds '#'.)
  // What an earlier attempt left on the daemon (a checkpoint, finished replicas) is put where
  // the runner looks for it, so it resumes as it would on the daemon's own disk.
  job.checkpoint_path.clear();
  for (const auto& name : j["files"]) {
    const std::string n = name.get<std::string>();
    const auto f = call("GET", "/api/jobs/" + std::to_string(job.id) + "/files/" + n + "?lease=" + percent_encoded(job.worker), nullptr);
    if (f.status != 200) throw Error(where() + ": job " + std::to_string(job.id) + ": cannot download " + n + ": " + error_of(f));
    write_atomically(local_dir_ / n, f.body);
    if (n == jobs::checkpoint_file_name(job.id)) job.checkpoint_path = (local_dir_ / n).string();
  }
  // A preset that is a file on the daemon's machine (a calibrated soil model) comes along.
  if (j.contains("preset_json") && j["preset_json"].is_object()) {
    const fs::path preset = local_dir_ / (stem + ".preset.json");
    write_atomically(preset, j["preset_json"].dump(2));
    job.params.preset = preset.string();
  }
  return job;
}

bool HttpJobSource::upload(const jobs::Job& job, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read for upload");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string target = "/api/jobs/" + std::to_string(job.id) + "/files/" + file.filename().string() + "?lease=" + percent_encoded(job.worker);
  const auto r = http_request(daemon_, "PUT", target, bytes, std::chrono::seconds(600), "application/x-hdf5");
  if (r.status == 409) return false;
  if (r.status != 201) throw Error(where() + ": upload of " + file.filename().string() + ": HTTP " + std::to_string(r.status) + ": " + error_of(r));
  return true;
}

bool HttpJobSource::heartbeat(const jobs::Job& job, double progress, const std::string& checkpoint_path) {
  nlohmann::json body{{"lease", job.worker}, {"progress", progress}};
  if (!checkpoint_path.empty()) {
    if (!upload(job, checkpoint_path)) return false;
    body["checkpoint"] = fs::path(checkpoint_path).filename().string();
  }
  const auto r = call("POST", "/api/jobs/" + std::to_string(job.id) + "/heartbeat", body);
  if (r.status == 409) return false;
  if (r.status != 200) throw Error(where() + ": heartbeat of job " + std::to_string(job.id) + ": HTTP " + std::to_string(r.status));
  return true;
}

bool HttpJobSource::complete(const jobs::Job& job, const jobs::RunnerResult& result) {
  // The result and every replica's file, then the completion naming them.
  if (!upload(job, result.result_path)) return false;
  if (const auto pass = simlink::PassJobSummary::try_from_json(result.summary))
    for (const auto& rep : pass->replicas)
      if (!rep.file.empty()) {
        const fs::path f = rep.file;
        if (f != fs::path(result.result_path) && fs::is_regular_file(f) && !upload(job, f)) return false;
      }
  const auto r = call("POST", "/api/jobs/" + std::to_string(job.id) + "/complete",
                      {{"lease", job.worker}, {"result", fs::path(result.result_path).filename().string()}, {"summary", result.summary}});
  if (r.status == 409) return false;
  if (r.status != 200) throw Error(where() + ": completing job " + std::to_string(job.id) + ": HTTP " + std::to_string(r.status) + ": " + error_of(r));
  return true;
}

bool HttpJobSource::fail(const jobs::Job& job, const std::string& error) {
  const auto r = call("POST", "/api/jobs/" + std::to_string(job.id) + "/fail", {{"lease", job.worker}, {"error", error}});
  return r.status == 200;
}

bool HttpJobSource::release(const jobs::Job& job) {
  const auto r = call("POST", "/api/jobs/" + std::to_string(job.id) + "/release", {{"lease", job.worker}});
  return r.status == 200;
}

std::optional<jobs::JobState> HttpJobSource::state(const jobs::Job& job) {
  const auto r = call("GET", "/api/jobs/" + std::to_string(job.id), nullptr);
  if (r.status != 200) return std::nullopt;
  return jobs::job_state_from_name(nlohmann::json::parse(r.body).at("state").get<std::string>());
}

}  // namespace furrow::web
