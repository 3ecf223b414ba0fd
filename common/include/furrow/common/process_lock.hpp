#pragma once
// One process at a time for a resource that two would corrupt (a daemon's database and its
// journal folder): an exclusive flock on a lock file, held for the object's life and let go by
// the kernel if the process dies, with the holder's pid written in the file so that a second
// start can say who holds it.
#include <filesystem>
#include <optional>
#include <string>
#include <sys/types.h>

namespace furrow {

class ProcessLock {
 public:
  // Takes the lock or throws furrow::Error "<what>: in use by another <holder> (pid N; lock
  // file F)". `what` names the resource ("database field.db").
  ProcessLock(const std::filesystem::path& lock_file, const std::string& what, const std::string& holder = "furrow serve");
  ~ProcessLock();
  ProcessLock(const ProcessLock&) = delete;
  ProcessLock& operator=(const ProcessLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // The pid holding `lock_file`, or nullopt when nobody holds it (the file may be absent).
  static std::optional<pid_t> holder(const std::filesystem::path& lock_file);

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// Where the daemon's lock files are: beside the database, and in the journal folder.
std::filesystem::path database_lock_file(const std::filesystem::path& db);
std::filesystem::path journal_dir_lock_file(const std::filesystem::path& journal_dir);

}  // namespace furrow
