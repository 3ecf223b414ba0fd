// file://PATH?rate=realtime|max — replays a recording. A raw journal (told by its magic) is
// replayed record by record, each record one chunk, with the recorded gaps between arrivals
// when rate=realtime; any other file is a plain byte recording, sent in chunks, paced at
// bytes_per_s when rate=realtime. rate=max: as fast as the io loop takes them (one chunk per
// handler, so other work on the loop keeps running). At the end the state is `finished`.
//
// Parameters: rate=realtime|max (default realtime); bytes_per_s=N (plain recordings, default
// 2300: the default 23-byte frame at 100 Hz); max_gap_ms=N (journal, realtime: longer gaps
// are shortened to N; default: keep them); clock=now|original (journal: deliver the recorded
// arrival times instead of the replay's; default now).
//
// A file that cannot be opened or read takes the link down and is retried with backoff,
// carrying on where it stopped.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include <boost/asio/post.hpp>

#include "furrow/common/error.hpp"
#include "furrow/daq/recording.hpp"
#include "link_base.hpp"

namespace furrow::daq::detail {
namespace {

struct FileOptions {
  bool realtime = true;
  std::uint64_t bytes_per_s = 2300;
  std::optional<std::chrono::milliseconds> max_gap;
  bool original_clock = false;
};

constexpr std::size_t kMaxChunk = 4096;  // plain recording at rate=max

class FileLink final : public Link {
 public:
  FileLink(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy, std::filesystem::path path,
           FileOptions o)
      : Link(io, std::move(uri), policy), path_(std::move(path)), o_(o), timer_(io) {}

 private:
  using Steady = std::chrono::steady_clock;

  void begin() override { open(); }

  void open() {
    count_attempt();
    std::error_code fec;
    if (!std::filesystem::is_regular_file(path_, fec))
      return fail(fec ? fec.message() : std::filesystem::exists(path_) ? "not a regular file" : "No such file or directory");
    try {
      // The same reader as `furrow replay`; a reopen carries on at the chunk it stopped before.
      reader_.emplace(path_.string(), pos_);
    } catch (const Error& e) {
      reader_.reset();
      return fail_and_retry(e.what(), [this] { open(); });
    }
    start_ = Steady::now() - replay_t_;  // a reopen carries on the pacing where it stopped
    link_up();
    if (!stopped()) next();
  }

  void fail(const std::string& why) { fail_and_retry(path_.string() + ": " + why, [this] { open(); }); }

  void finish() {
    reader_.reset();
    set_state(LinkState::finished);
  }

  // Prepares the next chunk and waits until it is due.
  void next() {
    const bool journal = reader_->is_journal();
    const std::size_t want =
        o_.realtime ? static_cast<std::size_t>(std::clamp<std::uint64_t>(o_.bytes_per_s / 100, 1, kMaxChunk)) : kMaxChunk;
    try {
      if (!reader_->next(chunk_, want)) return finish();
    } catch (const Error& e) {
      reader_.reset();
      return fail_and_retry(e.what(), [this] { open(); });
    }
    if (journal) {
      const std::int64_t at = *chunk_.arrival_unix_us;
      if (last_arrival_) {
        std::chrono::microseconds gap(std::max<std::int64_t>(0, at - *last_arrival_));
        if (o_.max_gap) gap = std::min<std::chrono::microseconds>(gap, *o_.max_gap);
        replay_t_ += gap;
      }
      last_arrival_ = at;
    } else {
      // Due when its first byte is, at bytes_per_s.
      replay_t_ = std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(
          static_cast<double>(chunk_.offset) / static_cast<double>(o_.bytes_per_s)));
    }
    if (!o_.realtime) {
      boost::asio::post(io_, guarded([this, g = gen_] {
        if (g == gen_) emit();
      }));
      return;
    }
    timer_.expires_at(start_ + replay_t_);
    timer_.async_wait(guarded([this, g = gen_](const boost::system::error_code& ec) {
      if (!ec && g == gen_) emit();
    }));
  }

  void emit() {
    const auto now = Clock::now();
    const auto at = o_.original_clock && chunk_.arrival_unix_us
                        ? Clock::time_point(std::chrono::microseconds(*chunk_.arrival_unix_us))
                        : now;
    pos_ = reader_->position();  // this chunk is delivered: a reopen starts after it
    deliver(chunk_.bytes.data(), chunk_.bytes.size(), at);
    if (!stopped()) next();
  }

  void close_all() noexcept override {
    ++gen_;
    boost::system::error_code ec;
    timer_.cancel(ec);
    reader_.reset();
  }

  std::filesystem::path path_;
  FileOptions o_;
  boost::asio::steady_timer timer_;
  std::optional<RecordingReader> reader_;
  RecordingChunk chunk_;
  std::optional<std::int64_t> last_arrival_;
  std::uint64_t pos_ = 0;  // where the next undelivered chunk starts
  Steady::time_point start_{};
  Steady::duration replay_t_{};  // when the current chunk is due, from the start of the replay
};

std::uint64_t positive_param(const SourceUri& uri, const std::string& key, std::uint64_t max) {
  const std::string& v = uri.query.at(key);
  if (v.empty() || v.size() > 12 || v.find_first_not_of("0123456789") != std::string::npos || std::stoull(v) == 0 ||
      std::stoull(v) > max)
    throw Error(uri.text + ": parameter '" + key + "': '" + v + "' is not a whole number in 1.." + std::to_string(max));
  return std::stoull(v);
}

}  // namespace

std::unique_ptr<Source> make_file_source(boost::asio::io_context& io, const SourceUri& uri, ReconnectPolicy policy) {
  check_params(uri, {"rate", "bytes_per_s", "max_gap_ms", "clock"});
  FileOptions o;
  if (const auto it = uri.query.find("rate"); it != uri.query.end()) {
    if (it->second != "realtime" && it->second != "max")
      throw Error(uri.text + ": parameter 'rate': '" + it->second + "' is not realtime or max");
    o.realtime = it->second == "realtime";
  }
  if (uri.query.count("bytes_per_s")) o.bytes_per_s = positive_param(uri, "bytes_per_s", 100'000'000);
  if (uri.query.count("max_gap_ms")) o.max_gap = std::chrono::milliseconds(positive_param(uri, "max_gap_ms", 86'400'000));
  if (const auto it = uri.query.find("clock"); it != uri.query.end()) {
    if (it->second != "now" && it->second != "original")
      throw Error(uri.text + ": parameter 'clock': '" + it->second + "' is not now or original");
    o.original_clock = it->second == "original";
  }
  return make_link_source<FileLink>(io, uri, policy, std::filesystem::path(uri.target), o);
}

}  // namespace furrow::daq::detail
