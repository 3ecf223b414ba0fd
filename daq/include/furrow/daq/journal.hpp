#pragma once
// The raw journal: every chunk of bytes received, with its arrival time, appended before it
// is decoded, so a run can be rebuilt (other layout, calibration, geometry) or recovered after
// a crash. Format: docs/journal.md.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "furrow/common/error.hpp"

namespace furrow::daq {

// Format constants (docs/journal.md).
inline constexpr std::uint64_t kJournalHeaderSize = 16;
inline constexpr std::uint64_t kJournalRecordOverhead = 16;     // arrival, length, CRC
inline constexpr std::uint32_t kJournalMaxRecord = 16u << 20;   // longest chunk a record holds
// CRC-32 (IEEE 802.3, as zlib: reflected 0xEDB88320, init and final XOR 0xFFFFFFFF); pass the
// previous result to continue. Check value of "123456789": 0xCBF43926.
std::uint32_t journal_crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);
// True if the file starts with the journal magic (false if it cannot be read).
bool is_journal_file(const std::filesystem::path& path);

struct JournalRecord {
  std::int64_t arrival_unix_us = 0;
  std::uint64_t offset = 0;   // file offset of the record
  std::vector<std::uint8_t> bytes;
};

// A write or sync that failed, and what it cost: the records from `lost_from` on that had been
// appended but are not in the file (the one being appended included).
struct JournalWriteError : Error {
  JournalWriteError(const std::string& what, std::uint64_t lost_from, std::uint64_t records, std::uint64_t bytes)
      : Error(what), lost_from(lost_from), records_lost(records), bytes_lost(bytes) {}
  std::uint64_t lost_from;
  std::uint64_t records_lost;  // chunks that will never be read back
  std::uint64_t bytes_lost;    // their payload bytes
};

class JournalWriter {
 public:
  // Opens for appending (creating the file with its header if new). A torn last record left
  // by a crash is cut off first, so appends always follow a whole record. Throws
  // furrow::Error naming the file when it cannot be opened, is not a journal, is held by
  // another writer (flock), or has a damaged record followed by more than 1 MiB holding
  // whole records (that is not a torn tail; nothing is cut, the file needs a look).
  explicit JournalWriter(const std::filesystem::path& path);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  // Returns the offset of the appended record. Throws JournalWriteError on a write failure
  // (full disk), naming the file; the caller reports it and keeps trying. After a failure the
  // file is cut back to its last whole record on disk (records appended since the last
  // flush() may be lost with it; the error says from which offset, and how many) and size()
  // follows. An append that returns has only reached stdio's buffer: flush() says whether it
  // reached the disk.
  std::uint64_t append(std::int64_t arrival_unix_us, std::span<const std::uint8_t> bytes);
  // fflush + fdatasync: what has been appended survives a power cut. Throws JournalWriteError.
  void flush();
  std::uint64_t size() const { return size_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  [[noreturn]] void write_failed(int err, const char* what);
  std::FILE* f_ = nullptr;
  std::uint64_t size_ = 0;
  std::uint64_t synced_ = 0;  // end of the records known to be on disk
  struct Unsynced {
    std::uint64_t offset, payload;
  };
  std::vector<Unsynced> unsynced_;  // records appended since the last successful flush()
};

class JournalReader {
 public:
  explicit JournalReader(const std::filesystem::path& path);  // throws furrow::Error naming the file
  // Calls `fn` for each whole record with offset in [from, to); stops at a torn tail.
  // Returns the offset just past the last whole record read.
  // `from` is 0 (the first record), a record's offset, or a value this returned; a
  // record that fails its CRC or has an impossible length ends the read like a torn tail.
  // Returns max(from, header size) when no record was read. Throws furrow::Error naming
  // the file when it cannot be read (not for a torn tail).
  std::uint64_t for_each(const std::function<void(const JournalRecord&)>& fn, std::uint64_t from = 0,
                         std::uint64_t to = UINT64_MAX);

 private:
  std::filesystem::path path_;
};

}  // namespace furrow::daq
