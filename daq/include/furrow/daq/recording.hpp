#pragma once
// A recording read back as chunks, whatever wrote it: a raw journal of the daemon's (told by
// its magic) record by record, with each chunk's arrival time, or any other file (the
// collector's bytes as captured) in chunks of plain bytes. The `file://` source and `furrow
// replay` both read through this, so a file one of them reads the other reads the same way.
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "furrow/daq/journal.hpp"

namespace furrow::daq {

struct RecordingChunk {
  std::vector<std::uint8_t> bytes;
  std::optional<std::int64_t> arrival_unix_us;  // journals only
  std::uint64_t offset = 0;                     // of the record (journal) or of the first byte
};

class RecordingReader {
 public:
  // `path` "-" reads standard input (a journal on it is told by its magic too). `from` carries
  // on where an earlier reader stopped (a value position() returned). Throws furrow::Error
  // naming the file when it cannot be opened or its journal header is bad.
  explicit RecordingReader(std::string path, std::uint64_t from = 0);
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  bool is_journal() const { return journal_; }
  const std::string& path() const { return path_; }

  // The next chunk: one journal record, or at most `max_plain_bytes` of a plain recording.
  // Returns false at the end. Throws furrow::Error naming the file on a read error.
  bool next(RecordingChunk& out, std::size_t max_plain_bytes = 64 * 1024);

  // Where the next chunk starts (a journal record's offset, or a plain file's byte count).
  std::uint64_t position() const { return position_; }
  // A journal that ended in a torn or damaged record before the end of the file: how many
  // bytes were left unread after the last whole record (0 for plain files, and for journals
  // read to their end).
  std::uint64_t unread_tail_bytes() const;

 private:
  struct Closer {
    void operator()(std::FILE* f) const {
      if (f && f != stdin) std::fclose(f);
    }
  };
  std::string path_;
  bool journal_ = false;
  std::unique_ptr<std::FILE, Closer> plain_;
  std::vector<std::uint8_t> peeked_;  // stdin: the bytes read to look for the magic
  std::optional<JournalReader> reader_;
  std::deque<JournalRecord> batch_;
  std::uint64_t position_ = 0;
  bool journal_done_ = false;
};

}  // namespace furrow::daq
