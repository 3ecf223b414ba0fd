#include "furrow/jobs/job_files.hpp"

#include <charconv>
#include <string_view>

namespace furrow::jobs {

namespace {
constexpr std::string_view kCheckpointSuffix = ".ckpt.h5";
std::string job_stem(std::int64_t job_id) { return "job-" + std::to_string(job_id); }
}  // namespace

std::string replica_file_name(std::int64_t job_id, int k) {
  return replica_path(job_stem(job_id) + ".h5", k).string();
}

std::string checkpoint_file_name(std::int64_t job_id, int k) {
  return replica_path(job_stem(job_id) + std::string(kCheckpointSuffix), k).string();
}

std::filesystem::path replica_path(const std::filesystem::path& file, int k) {
  if (k == 0) return file;
  // The replica's number goes before the whole suffix, so a checkpoint keeps its name's kind.
  const std::string name = file.filename().string();
  const bool checkpoint = name.size() >= kCheckpointSuffix.size() &&
                          name.compare(name.size() - kCheckpointSuffix.size(), kCheckpointSuffix.size(), kCheckpointSuffix) == 0;
  const std::size_t cut = checkpoint ? name.size() - kCheckpointSuffix.size() : name.size() - file.extension().string().size();
  auto p = file;
  p.replace_filename(name.substr(0, cut) + "-r" + std::to_string(k + 1) + name.substr(cut));
  return p;
}

std::filesystem::path calibration_progress_file(const std::filesystem::path& dir, std::int64_t id) {
  return dir / (job_stem(id) + ".calibration.json");
}
std::filesystem::path calibration_dir(const std::filesystem::path& dir, std::int64_t id) {
  return dir / (job_stem(id) + "-calibration");
}
std::filesystem::path soil_test_stem(const std::filesystem::path& dir, std::int64_t id, const std::string& test) {
  return dir / (job_stem(id) + "." + test);
}

namespace {
// Reads the decimal digits at the front of `s` (1 to max_digits of them, no sign, no leading
// zero), and moves `s` past them.
bool take_number(std::string_view& s, std::size_t max_digits, std::int64_t& out) {
  std::size_t n = 0;
  while (n < s.size() && s[n] >= '0' && s[n] <= '9') ++n;
  if (n == 0 || n > max_digits || (n > 1 && s[0] == '0')) return false;
  const auto r = std::from_chars(s.data(), s.data() + n, out);
  if (r.ec != std::errc()) return false;
  s.remove_prefix(n);
  return true;
}
bool take(std::string_view& s, std::string_view word) {
  if (s.substr(0, word.size()) != word) return false;
  s.remove_prefix(word.size());
  return true;
}
}  // namespace

bool parse_job_file_name(const std::string& name, JobFileName& out) {
  std::string_view s(name);
  JobFileName f;
  if (!take(s, "job-") || !take_number(s, 18, f.job_id) || f.job_id <= 0) return false;
  if (take(s, "-r")) {
    std::int64_t k = 0;
    // "-r1" would be the result under a second name: replicas are numbered from 2.
    if (!take_number(s, 3, k) || k < 2) return false;
    f.replica = int(k - 1);
  }
  f.checkpoint = take(s, ".ckpt");
  if (s != ".h5") return false;
  out = f;
  return true;
}

bool is_job_file(std::int64_t job_id, const std::string& name) {
  JobFileName f;
  return parse_job_file_name(name, f) && f.job_id == job_id;
}

}  // namespace furrow::jobs
