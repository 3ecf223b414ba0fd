#include "furrow/store/replay.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"

namespace furrow::store {
namespace {

void fill_config_json(ReplayOptions& o) {
  o.info.layout = o.layout.to_json();
  o.info.calibration = o.calibration.to_json();
  o.info.geometry = o.geometry.to_json();
}

ReplayResult store_run(RunStore& store, const RunInfo& info, const std::vector<decoder::Sample>& samples,
                       const decoder::DecodeCounters& counters, const std::array<double, 3>& tare) {
  ReplayResult r;
  sql::Transaction tx(store.db());
  r.run_id = store.create_run(info, "open");
  store.append_samples(r.run_id, samples);
  r.summary = summarise(samples, counters, tare);
  store.finish_run(r.run_id, r.summary, "complete");
  tx.commit();
  return r;
}

}  // namespace

ReplayResult replay_recording(RunStore& store, const std::string& input, ReplayOptions opts) {
  opts.calibration.check_channel_count(opts.layout.channels.size(), "calibration '" + opts.calibration.name + "'");
  fill_config_json(opts);
  std::FILE* f = input == "-" ? stdin : std::fopen(input.c_str(), "rb");
  if (!f) throw Error(input + ": cannot open recording: " + std::strerror(errno));
  decoder::FrameDecoder dec(opts.layout);
  decoder::SampleBuilder builder(opts.calibration, opts.geometry.links_at(opts.info.depth_setpoint_mm));
  std::vector<std::uint8_t> buf(opts.chunk_bytes);
  std::vector<decoder::Frame> frames;
  std::vector<decoder::Sample> samples;
  std::error_code ec;
  if (input != "-") {
    // A recording holds at most one sample per frame length of bytes.
    const auto bytes = std::filesystem::file_size(input, ec);
    if (!ec) samples.reserve(static_cast<std::size_t>(bytes / opts.layout.frame_length) + 16);
  }
  for (;;) {
    const std::size_t n = std::fread(buf.data(), 1, buf.size(), f);
    if (n == 0) break;
    frames.clear();
    dec.feed({buf.data(), n}, frames);
    for (const auto& fr : frames) builder.push(fr, samples);
  }
  const bool read_error = std::ferror(f) != 0;
  if (f != stdin) std::fclose(f);
  if (read_error) throw Error(input + ": read error");
  frames.clear();
  dec.finish(frames);
  for (const auto& fr : frames) builder.push(fr, samples);
  builder.finish(samples);
  if (opts.info.source.empty()) opts.info.source = "file:" + input;
  return store_run(store, opts.info, samples, dec.counters(), builder.zero_counts());
}

ReplayResult import_csv(RunStore& store, const std::filesystem::path& csv, ReplayOptions opts) {
  fill_config_json(opts);
  std::ifstream in(csv);
  if (!in) throw Error(csv.string() + ": cannot open for reading");
  const std::string where = csv.string();
  std::string line;
  std::size_t line_no = 0;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : s) {
      if (c == ',') { out.push_back(cur); cur.clear(); }
      else if (c != '\r') cur += c;
    }
    out.push_back(cur);
    for (auto& x : out) {
      while (!x.empty() && x.front() == ' ') x.erase(x.begin());
      while (!x.empty() && x.back() == ' ') x.pop_back();
    }
    return out;
  };
  // Header: find the columns by name so other loggers' column order works.
  int col_t = -1, col_top = -1, col_left = -1, col_right = -1;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    header = split(line);
    break;
  }
  if (header.empty()) throw Error(where + ": empty file, expected a header line");
  for (std::size_t i = 0; i < header.size(); ++i) {
    const auto& h = header[i];
    if (h == "t_s" || h == "time_s") col_t = static_cast<int>(i);
    else if (h == "top_link_n" || h == "force_top_n") col_top = static_cast<int>(i);
    else if (h == "left_pin_n" || h == "force_left_n") col_left = static_cast<int>(i);
    else if (h == "right_pin_n" || h == "force_right_n") col_right = static_cast<int>(i);
  }
  const char* missing = col_t < 0 ? "t_s" : col_top < 0 ? "top_link_n" : col_left < 0 ? "left_pin_n"
                      : col_right < 0 ? "right_pin_n" : nullptr;
  if (missing)
    throw Error(where + ":" + std::to_string(line_no) + ": header has no column '" + missing +
                "' (expected t_s, top_link_n, left_pin_n, right_pin_n)");
  const auto links = opts.geometry.links_at(opts.info.depth_setpoint_mm);
  std::vector<decoder::Sample> samples;
  double first_t = NAN, last_t = -INFINITY;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    const auto cells = split(line);
    auto num = [&](int col, const char* name) {
      if (col >= static_cast<int>(cells.size()))
        throw Error(where + ":" + std::to_string(line_no) + ": column " + std::to_string(col + 1) +
                    " (" + name + ") missing");
      const std::string& c = cells[static_cast<std::size_t>(col)];
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      if (c.empty() || end != c.c_str() + c.size() || !std::isfinite(v))
        throw Error(where + ":" + std::to_string(line_no) + ": column " + std::to_string(col + 1) +
                    " (" + name + "): '" + c + "' is not a number");
      return v;
    };
    decoder::Sample s;
    const double t = num(col_t, "t_s");
    if (t <= last_t)
      throw Error(where + ":" + std::to_string(line_no) + ": column " + std::to_string(col_t + 1) +
                  " (t_s): time does not increase");
    last_t = t;
    if (std::isnan(first_t)) first_t = t;
    s.seq = samples.size();
    s.t_s = t - first_t;
    s.counts = {NAN, NAN, NAN};
    s.force_n = {num(col_top, "top_link_n"), num(col_left, "left_pin_n"), num(col_right, "right_pin_n")};
    const auto F = links.implement_force(s.force_n[0], s.force_n[1], s.force_n[2]);
    s.draft_n = F.x;
    s.vertical_n = F.z;
    s.lateral_n = F.y;
    samples.push_back(s);
  }
  if (opts.info.source.empty()) opts.info.source = "csv:" + csv.string();
  decoder::DecodeCounters counters;
  counters.samples = samples.size();
  return store_run(store, opts.info, samples, counters, {0, 0, 0});
}

}  // namespace furrow::store
