#include "furrow/fieldlog/replay.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "furrow/common/text.hpp"
#include "furrow/daq/recording.hpp"
#include "furrow/decoder/pipeline.hpp"

namespace furrow::fieldlog {
namespace {

void fill_config_json(ReplayOptions& o) {
  o.info.layout = o.layout.to_json();
  o.info.calibration = o.calibration.to_json();
  o.info.geometry = o.geometry.to_json();
}

std::string counters_text(const decoder::DecodeCounters& c) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%llu bytes, %llu CRC-good frames, %llu CRC failures, %llu of another type",
                static_cast<unsigned long long>(c.bytes_in), static_cast<unsigned long long>(c.good_frames),
                static_cast<unsigned long long>(c.crc_failures), static_cast<unsigned long long>(c.unknown_type));
  return buf;
}

}  // namespace

ReplayResult replay_recording(store::RunStore& store, const std::string& input, ReplayOptions opts) {
  opts.calibration.check_channel_count(opts.layout.channels.size(), "calibration '" + opts.calibration.name + "'");
  fill_config_json(opts);
  const std::string name = input == "-" ? "standard input" : input;
  daq::RecordingReader reader(input);
  decoder::Pipeline pipeline(opts.layout, opts.calibration, opts.geometry.links_at(opts.info.depth_setpoint_mm));
  daq::RecordingChunk chunk;
  if (opts.info.source.empty()) opts.info.source = "file:" + input;

  ReplayResult r;
  sql::Transaction tx(store.db());
  r.run_id = store.create_run(opts.info, store::RunState::open);
  store::SampleAppender out(store, r.run_id);
  while (reader.next(chunk, opts.chunk_bytes)) {
    pipeline.feed(chunk.bytes, out.pending());
    out.flush_if_full();
  }
  pipeline.finish(out.pending());
  if (out.count() == 0)
    throw Error(name + ": no sample frame in it (" + counters_text(pipeline.counters()) + " with layout '" + opts.layout.name +
                "'); nothing stored. Is it a recording of this collector, with this layout?");
  if (const auto tail = reader.unread_tail_bytes())
    r.warning = name + ": the journal ends in a torn or damaged record at offset " + std::to_string(reader.position()) +
                "; the " + std::to_string(tail) + " bytes after it were not read";
  r.summary = out.summary(pipeline.counters(), pipeline.zero_counts());
  store.finish_run(r.run_id, r.summary, store::RunState::complete);
  tx.commit();
  return r;
}

ReplayResult import_csv(store::RunStore& store, const std::filesystem::path& csv, ReplayOptions opts) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw Error(csv.string() + ": cannot open for reading");
  if (opts.info.source.empty()) opts.info.source = "csv:" + csv.string();
  return import_csv(store, in, csv.string(), std::move(opts));
}

ReplayResult import_csv(store::RunStore& store, std::istream& in, const std::string& where, ReplayOptions opts) {
  fill_config_json(opts);
  std::string line;
  std::size_t line_no = 0;
  auto at = [&] { return where + ":" + std::to_string(line_no); };
  // A line is text: other loggers' CSVs are, and the error messages below echo cells.
  auto next_line = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_no;
    require_utf8(line, at());
    return true;
  };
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
  while (next_line()) {
    if (line.empty() || line == "\r" || line[0] == '#') continue;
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
    throw Error(at() + ": header has no column '" + missing + "' (expected t_s, top_link_n, left_pin_n, right_pin_n)");
  const auto links = opts.geometry.links_at(opts.info.depth_setpoint_mm);
  if (opts.info.source.empty()) opts.info.source = "csv:" + where;

  ReplayResult r;
  sql::Transaction tx(store.db());
  r.run_id = store.create_run(opts.info, store::RunState::open);
  store::SampleAppender out(store, r.run_id);
  double first_t = NAN, last_t = -INFINITY;
  while (next_line()) {
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    const auto cells = split(line);
    auto num = [&](int col, const char* name) {
      if (col >= static_cast<int>(cells.size()))
        throw Error(at() + ": column " + std::to_string(col + 1) + " (" + name + ") missing");
      const std::string& c = cells[static_cast<std::size_t>(col)];
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      if (c.empty() || end != c.c_str() + c.size() || !std::isfinite(v))
        throw Error(at() + ": column " + std::to_string(col + 1) + " (" + name + "): '" + c.substr(0, 40) +
                    "' is not a number");
      return v;
    };
    decoder::Sample s;
    const double t = num(col_t, "t_s");
    if (t <= last_t) throw Error(at() + ": column " + std::to_string(col_t + 1) + " (t_s): time does not increase");
    last_t = t;
    if (std::isnan(first_t)) first_t = t;
    s.seq = static_cast<std::uint64_t>(out.count());
    s.t_s = t - first_t;
    s.counts = {NAN, NAN, NAN};
    s.force_n = {num(col_top, "top_link_n"), num(col_left, "left_pin_n"), num(col_right, "right_pin_n")};
    const auto F = links.implement_force(s.force_n[0], s.force_n[1], s.force_n[2]);
    s.draft_n = F.x;
    s.vertical_n = F.z;
    s.lateral_n = F.y;
    out.pending().push_back(s);
    out.flush_if_full();
  }
  if (in.bad()) throw Error(where + ": read error after line " + std::to_string(line_no));
  if (out.count() == 0) throw Error(where + ": a header but no data rows; nothing stored");
  decoder::DecodeCounters counters;
  counters.samples = static_cast<std::uint64_t>(out.count());
  r.summary = out.summary(counters, {0, 0, 0});
  store.finish_run(r.run_id, r.summary, store::RunState::complete);
  tx.commit();
  return r;
}

}  // namespace furrow::fieldlog
