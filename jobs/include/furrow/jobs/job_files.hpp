#pragma once
// The names of a job's files in a result folder, spelled once: the result `job-ID.h5`, its
// replicas `job-ID-rK.h5` (K = 2, 3, ...), and the checkpoint of each, `.ckpt.h5` in place of
// `.h5`; a calibration's saved trials `job-ID.calibration.json` and its trials' folder
// `job-ID-calibration/`; a soil test's `job-ID.TEST.h5` and `.svg`. The daemon's upload route,
// a worker's claim and the local runner all use these, so a name that is not one of them is
// refused wherever it arrives.
#include <cstdint>
#include <filesystem>
#include <string>

namespace furrow::jobs {

// Replica k (0-based): k = 0 is the result itself, k >= 1 is "-r<k+1>".
std::string replica_file_name(std::int64_t job_id, int k = 0);
std::string checkpoint_file_name(std::int64_t job_id, int k = 0);

// Replica k of any pass file (a job's, or a calibration trial's): "-r<k+1>" before its whole
// suffix, so job-5.h5 -> job-5-r2.h5 and job-5.ckpt.h5 -> job-5-r2.ckpt.h5; k = 0 is `file`.
std::filesystem::path replica_path(const std::filesystem::path& file, int k);

// A calibration job's trials so far (a resumed job retraces them) and the folder of its trials' files.
std::filesystem::path calibration_progress_file(const std::filesystem::path& dir, std::int64_t id);
std::filesystem::path calibration_dir(const std::filesystem::path& dir, std::int64_t id);
// A soil test job's files without their extension: `job-ID.TEST` (+ ".h5", ".svg").
std::filesystem::path soil_test_stem(const std::filesystem::path& dir, std::int64_t id, const std::string& test);

inline std::filesystem::path result_file(const std::filesystem::path& dir, std::int64_t id) {
  return dir / replica_file_name(id);
}
inline std::filesystem::path checkpoint_file(const std::filesystem::path& dir, std::int64_t id) {
  return dir / checkpoint_file_name(id);
}

// What a file name says of a job: which replica, whether a checkpoint.
struct JobFileName {
  std::int64_t job_id = 0;
  int replica = 0;         // 0-based, as replica_file_name
  bool checkpoint = false;
};
// The name parsed, if it is exactly one of the names above (no folder, no other text; at most
// 999 replicas); else false.
bool parse_job_file_name(const std::string& name, JobFileName& out);
// True when `name` is one of job `job_id`'s own file names.
bool is_job_file(std::int64_t job_id, const std::string& name);

}  // namespace furrow::jobs
