#include "furrow/daq/recording.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "furrow/common/error.hpp"

namespace furrow::daq {
namespace {
constexpr std::uint64_t kBatchBytes = 256 * 1024;  // journal read-ahead
constexpr std::array<std::uint8_t, 8> kJournalMagic = {0x89, 'F', 'R', 'J', '\r', '\n', 0x1A, '\n'};
}  // namespace

RecordingReader::RecordingReader(std::string path, std::uint64_t from) : path_(std::move(path)) {
  if (path_ == "-") {
    // Standard input cannot be reopened by path: read enough to see the magic, and keep it.
    plain_.reset(stdin);
    peeked_.resize(kJournalMagic.size());
    const std::size_t n = std::fread(peeked_.data(), 1, peeked_.size(), stdin);
    peeked_.resize(n);
    if (std::ferror(stdin)) throw Error("standard input: read error: " + std::string(std::strerror(errno)));
    if (n == kJournalMagic.size() && std::equal(peeked_.begin(), peeked_.end(), kJournalMagic.begin()))
      throw Error("standard input: a raw journal cannot be replayed from a pipe; give its file name");
    position_ = 0;
    return;
  }
  journal_ = is_journal_file(path_);
  if (journal_) {
    reader_.emplace(path_);
    position_ = from;
    return;
  }
  plain_.reset(std::fopen(path_.c_str(), "rb"));
  if (!plain_) throw Error(path_ + ": cannot open recording: " + std::strerror(errno));
  if (from && std::fseek(plain_.get(), static_cast<long>(from), SEEK_SET) != 0)
    throw Error(path_ + ": cannot seek to byte " + std::to_string(from) + ": " + std::strerror(errno));
  position_ = from;
}

RecordingReader::~RecordingReader() = default;

bool RecordingReader::next(RecordingChunk& out, std::size_t max_plain_bytes) {
  if (journal_) {
    if (batch_.empty() && !journal_done_) {
      const std::uint64_t from = position_;
      const std::uint64_t end =
          reader_->for_each([this](const JournalRecord& r) { batch_.push_back(r); }, from, from + kBatchBytes);
      if (batch_.empty()) {
        journal_done_ = true;
        position_ = end;
      }
    }
    if (batch_.empty()) return false;
    JournalRecord& r = batch_.front();
    out.bytes = std::move(r.bytes);
    out.arrival_unix_us = r.arrival_unix_us;
    out.offset = r.offset;
    position_ = r.offset + kJournalRecordOverhead + out.bytes.size();
    batch_.pop_front();
    return true;
  }
  out.arrival_unix_us.reset();
  out.offset = position_;
  out.bytes.clear();
  if (!peeked_.empty()) {
    out.bytes.swap(peeked_);
    peeked_.clear();
  }
  const std::size_t want = std::max<std::size_t>(max_plain_bytes, 1);
  if (out.bytes.size() < want) {
    const std::size_t have = out.bytes.size();
    out.bytes.resize(want);
    const std::size_t n = std::fread(out.bytes.data() + have, 1, want - have, plain_.get());
    out.bytes.resize(have + n);
    if (n == 0 && std::ferror(plain_.get()))
      throw Error((path_ == "-" ? std::string("standard input") : path_) + ": read error: " + std::strerror(errno));
  }
  position_ += out.bytes.size();
  return !out.bytes.empty();
}

std::uint64_t RecordingReader::unread_tail_bytes() const {
  if (!journal_ || !journal_done_) return 0;
  struct stat st{};
  if (::stat(path_.c_str(), &st) != 0) return 0;
  const auto size = static_cast<std::uint64_t>(st.st_size);
  return size > position_ ? size - position_ : 0;
}

}  // namespace furrow::daq
