#include "furrow/fieldlog/replay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <utility>

#include "furrow/common/text.hpp"
#include "furrow/common/utc_time.hpp"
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

// The drafts' statistics overflow where each draft does not (their squares): a summary that is
// not finite would be stored as the run's mean and queue a simulation for it.
void require_finite_summary(const store::RunSummary& s, const std::string& where) {
  for (const auto& [what, value] : {std::pair<const char*, std::optional<double>>{"mean draft", s.mean_draft_n},
                                    {"draft standard deviation", s.draft_stddev_n},
                                    {"draft peak to peak", s.draft_peak_to_peak_n}})
    if (value && !std::isfinite(*value))
      throw Error(where + ": the run's " + what + " is out of range (the drafts are too large to add up); nothing stored");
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
  r.started_at = store.get_run(r.run_id)->started_at;
  r.started_from = opts.info.started_at.empty() ? "the time of the replay" : opts.started_from;
  return r;
}

ReplayResult import_csv(store::RunStore& store, const std::filesystem::path& csv, ReplayOptions opts,
                        const CsvMapping& mapping) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw Error(csv.string() + ": cannot open for reading");
  if (opts.info.source.empty()) opts.info.source = "csv:" + csv.string();
  return import_csv(store, in, csv.string(), std::move(opts), mapping);
}

namespace {

using CsvColumns = std::array<const CsvColumn*, 4>;

bool is_comment(const std::string& line) { return line.empty() || line[0] == '#'; }

// 'a', 'b' of the columns picked.
std::string quoted_names(const CsvColumns& columns, const std::array<bool, 4>& which) {
  std::string s;
  for (std::size_t k = 0; k < 4; ++k)
    if (which[k]) s += (s.empty() ? "'" : ", '") + columns[k]->names.front() + "'";
  return s;
}

// A start time the file states, before the data: catman's "Recorded" line.
struct RecordedLine {
  std::size_t line = 0;  // 0: none
  std::string label, text;
};

// Where the four columns are, and the units the file states for them.
struct CsvHeader {
  std::array<std::size_t, 4> col{};
  std::array<std::string, 4> file_unit;  // as the header or the units row states it
  std::array<std::size_t, 4> unit_line{};
  char delimiter = 0;
  std::size_t cells = 0;                    // the header line's
  std::size_t abs_col = SIZE_MAX;           // an absolute-time column, if there is one
  std::string abs_name;
  RecordedLine recorded;
};

std::string lower_ascii(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

// "Recorded";"2026-04-14 10:31:02", or "Start time: 14.04.2026 10:31:02" in one cell.
std::optional<RecordedLine> recorded_line(const std::vector<std::string>& cells, std::size_t line_no) {
  if (cells.empty()) return std::nullopt;
  std::string label = cells[0], text = cells.size() > 1 ? cells[1] : std::string();
  if (const auto colon = label.find(':'); colon != std::string::npos) {
    if (text.empty()) text = trim_blanks(std::string_view(label).substr(colon + 1));
    label = trim_blanks(std::string_view(label).substr(0, colon));
  }
  const std::string l = lower_ascii(label);
  if ((l != "recorded" && l != "recorded at" && l != "start time") || text.empty()) return std::nullopt;
  return RecordedLine{line_no, label, text};
}

// A header cell naming an absolute time: furrow's own export's t_utc, Dewesoft's "Abs. time"...
bool is_absolute_time_name(std::string_view cell) {
  std::string l = lower_ascii(cell);
  if (const auto b = l.find_first_of("[("); b != std::string::npos) l = trim_blanks(std::string_view(l).substr(0, b));
  for (const char* n : {"t_utc", "abs. time", "abs time", "absolute time", "date/time", "datetime", "timestamp"})
    if (l == n) return true;
  return false;
}

// The first line naming all four columns, so that the columns may come in any order and the
// lines catman writes about the export before it are passed over.
CsvHeader read_header(TextLines& lines, const std::string& where, const CsvMapping& mapping, const CsvColumns& columns) {
  std::string line;
  bool any_line = false;
  std::size_t closest_line = 0, closest_found = 0;
  std::array<bool, 4> closest_has{};
  RecordedLine recorded;
  while (lines.next(line)) {
    if (is_comment(line)) continue;
    any_line = true;
    const char d = mapping.delimiter ? mapping.delimiter : detect_delimiter(line);
    const auto cells = split_cells(line, d);
    if (recorded.line == 0)
      if (auto rec = recorded_line(cells, lines.line_no())) recorded = *rec;
    CsvHeader h;
    h.col.fill(cells.size());
    h.delimiter = d;
    h.cells = cells.size();
    h.recorded = recorded;
    const auto taken = [&](std::size_t i) { return std::find(h.col.begin(), h.col.end(), i) != h.col.end(); };
    std::size_t found = 0;
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t i = 0; i < cells.size() && h.col[k] == cells.size(); ++i)
        if (!taken(i) && columns[k]->matches(cells[i], h.file_unit[k])) {
          h.col[k] = i;
          ++found;
        }
    if (found == 4) {
      // A column named twice would be read from the first cell silently; which one the logger
      // meant is not known.
      std::string unit;
      for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t i = 0; i < cells.size(); ++i)
          if (!taken(i) && columns[k]->matches(cells[i], unit))
            throw Error(where + ":" + std::to_string(lines.line_no()) + ": the header names '" + columns[k]->names.front() +
                        "' twice, in columns " + std::to_string(h.col[k] + 1) + " ('" + printable_text(cells[h.col[k]].substr(0, 60)) +
                        "') and " + std::to_string(i + 1) + " ('" + printable_text(cells[i].substr(0, 60)) + "')");
      h.unit_line.fill(lines.line_no());
      for (std::size_t i = 0; i < cells.size() && h.abs_col == SIZE_MAX; ++i)
        if (!taken(i) && is_absolute_time_name(cells[i])) h.abs_col = i, h.abs_name = cells[i];
      return h;
    }
    if (found > closest_found) {
      closest_found = found;
      closest_line = lines.line_no();
      for (std::size_t k = 0; k < 4; ++k) closest_has[k] = h.col[k] < cells.size();
    }
  }
  if (!any_line) throw Error(where + ": empty file, expected a header line");
  std::string msg = where + ": no header line: no line names all of " + quoted_names(columns, {true, true, true, true}) +
                    " (the columns of " + mapping.where + (mapping.is_default() ? "; --mapping names another logger's)" : ")");
  if (closest_found > 0)
    msg += "; the closest, line " + std::to_string(closest_line) + ", has no " +
           quoted_names(columns, {!closest_has[0], !closest_has[1], !closest_has[2], !closest_has[3]});
  throw Error(msg);
}

// "FILE:LINE: column N (NAME)", for the messages about a cell.
std::string column_at(const std::string& where, const CsvHeader& h, const CsvColumns& columns, std::size_t k, std::size_t line_no) {
  return where + ":" + std::to_string(line_no) + ": column " + std::to_string(h.col[k] + 1) + " (" + columns[k]->names.front() + ")";
}

// A units row may follow the header (catman's "s";"kN";...): no mapped cell of it is a number.
// Returns true when `line` is left holding the first data row.
bool read_units_row(TextLines& lines, std::string& line, const std::string& where, CsvHeader& h, const CsvColumns& columns,
                    DecimalSeparator decimal) {
  std::string why;
  while (lines.next(line)) {
    if (is_comment(line)) continue;
    const auto cells = split_cells(line, h.delimiter);
    bool any = false, numbers = false;
    for (std::size_t k = 0; k < 4; ++k)
      if (h.col[k] < cells.size() && !cells[h.col[k]].empty()) {
        any = true;
        numbers = numbers || parse_number(cells[h.col[k]], decimal, why);
      }
    if (!any || numbers) return true;
    for (std::size_t k = 0; k < 4; ++k) {
      if (h.col[k] >= cells.size()) continue;
      std::string u = cells[h.col[k]];
      if (u.size() >= 2 && ((u.front() == '[' && u.back() == ']') || (u.front() == '(' && u.back() == ')')))
        u = trim_blanks(std::string_view(u).substr(1, u.size() - 2));
      if (u.empty()) continue;
      if (!h.file_unit[k].empty() && h.file_unit[k] != u)
        throw Error(column_at(where, h, columns, k, lines.line_no()) + ": the units row says '" + printable_text(u.substr(0, 40)) +
                    "', the header '" + printable_text(h.file_unit[k].substr(0, 40)) + "'");
      h.file_unit[k] = u;
      h.unit_line[k] = lines.line_no();
    }
    return false;
  }
  return false;
}

// Each column's factor to seconds or newtons: the file's unit, else the mapping's, else s and N.
std::array<double, 4> unit_factors(const std::string& where, const CsvHeader& h, const CsvColumns& columns, const CsvMapping& mapping) {
  std::array<double, 4> factor{};
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& c = *columns[k];
    std::string unit = h.file_unit[k];
    if (!unit.empty()) {
      if (!unit_factor(c.quantity, unit))
        throw Error(column_at(where, h, columns, k, h.unit_line[k]) + ": unknown unit '" + printable_text(unit.substr(0, 40)) + "' (" +
                    (c.quantity == Quantity::time ? "time" : "force") + " units furrow knows: " + known_units(c.quantity) + ")");
      if (!c.unit.empty() && c.unit != unit)
        throw Error(column_at(where, h, columns, k, h.unit_line[k]) + ": the file says '" + unit + "', " + mapping.where + " says '" +
                    c.unit + "'");
    } else {
      unit = c.unit.empty() ? (c.quantity == Quantity::time ? "s" : "N") : c.unit;
    }
    factor[k] = *unit_factor(c.quantity, unit) * c.scale;
  }
  return factor;
}

std::string time_text(std::int64_t us) { return utc_iso8601_us(us, us % 1000 == 0 ? TimeFormat::millis : TimeFormat::micros); }

std::string zone_words(bool had_zone) {
  if (had_zone) return "";
  const char* tz = std::getenv("TZ");
  return std::string(", which names no zone: read as local time (TZ ") + (tz && *tz ? tz : "unset, the system's") + ")";
}

// The run's start as the file states it, for an import given no --started-at: the absolute-time
// column's first row, else the "Recorded" line. Sets r.started_at and r.started_from, or warns
// of a time it cannot read (the run then starts at the import's time).
void start_from_file(const std::string& where, const CsvHeader& h, const std::vector<std::string>& row, std::size_t line_no,
                     ReplayResult& r) {
  bool zoned = false;
  if (h.abs_col < row.size() && !row[h.abs_col].empty()) {
    if (const auto us = parse_date_time_us(row[h.abs_col], true, &zoned)) {
      r.started_at = time_text(*us);
      r.started_from = "column " + std::to_string(h.abs_col + 1) + " ('" + printable_text(h.abs_name.substr(0, 40)) +
                       "') of line " + std::to_string(line_no) + zone_words(zoned);
      return;
    }
    r.warning = where + ":" + std::to_string(line_no) + ": column " + std::to_string(h.abs_col + 1) + " ('" +
                printable_text(h.abs_name.substr(0, 40)) + "'): '" + printable_text(row[h.abs_col].substr(0, 40)) +
                "' is not a date and time furrow reads; ";
  }
  if (h.recorded.line != 0) {
    if (const auto us = parse_date_time_us(h.recorded.text, true, &zoned)) {
      r.started_at = time_text(*us);
      r.started_from = "line " + std::to_string(h.recorded.line) + " ('" + printable_text(h.recorded.label.substr(0, 40)) +
                       "')" + zone_words(zoned);
      if (!r.warning.empty()) r.warning += "the start is the '" + printable_text(h.recorded.label) + "' line's";
      return;
    }
    r.warning += where + ":" + std::to_string(h.recorded.line) + ": '" + printable_text(h.recorded.label.substr(0, 40)) +
                 "' says '" + printable_text(h.recorded.text.substr(0, 40)) + "', not a date and time furrow reads; ";
  }
  if (!r.warning.empty()) r.warning += "the run starts at the time of the import (give --started-at)";
}

// A decimal comma with a ',' delimiter splits every number in two: the clash is named before a
// half number is read as a time or a force.
void check_cell_count(const CsvHeader& h, const std::vector<std::string>& cells, const std::string& at) {
  if (h.delimiter != ',' || cells.size() <= h.cells) return;
  for (std::size_t i = h.cells; i < cells.size(); ++i)
    if (!cells[i].empty())
      throw Error(at + ": rows have more cells than the header (" + std::to_string(cells.size()) + ", the header " +
                  std::to_string(h.cells) + "): a decimal comma with ',' as delimiter? Export with ';' between cells, "
                  "or with a decimal point");
}

}  // namespace

ReplayResult import_csv(store::RunStore& store, std::istream& in, const std::string& where, ReplayOptions opts,
                        const CsvMapping& mapping) {
  fill_config_json(opts);
  // Every line is decoded to UTF-8 on the way in: the messages below echo cells.
  TextLines lines(in, where, mapping.encoding);
  const CsvColumns columns{&mapping.time, &mapping.top_link, &mapping.left_pin, &mapping.right_pin};
  CsvHeader h = read_header(lines, where, mapping, columns);
  const auto decimal = resolve_decimal(mapping.decimal, h.delimiter);
  std::string line, why;
  bool have_row = read_units_row(lines, line, where, h, columns, decimal);
  const auto factor = unit_factors(where, h, columns, mapping);
  const auto& col = h.col;
  const auto at = [&](std::size_t k) { return column_at(where, h, columns, k, lines.line_no()); };

  const auto links = opts.geometry.links_at(opts.info.depth_setpoint_mm);
  if (opts.info.source.empty()) opts.info.source = "csv:" + where;
  ReplayResult r;
  // One transaction: a file refused at any line leaves no run behind.
  sql::Transaction tx(store.db());
  r.run_id = store.create_run(opts.info, store::RunState::open);
  store::SampleAppender out(store, r.run_id);
  double first_t = NAN, last_t = -INFINITY;
  for (; have_row || lines.next(line); have_row = false) {
    if (is_comment(line)) continue;
    const auto cells = split_cells(line, h.delimiter);
    // A row with no value in any mapped cell is no sample: Dewesoft ends its exports with them.
    bool any = false;
    for (std::size_t k = 0; k < 4; ++k) any = any || (col[k] < cells.size() && !cells[col[k]].empty());
    if (!any) continue;
    check_cell_count(h, cells, where + ":" + std::to_string(lines.line_no()));
    if (out.count() == 0 && opts.info.started_at.empty()) start_from_file(where, h, cells, lines.line_no(), r);
    std::array<double, 4> v{};
    for (std::size_t k = 0; k < 4; ++k) {
      if (col[k] >= cells.size()) throw Error(at(k) + " missing");
      const std::string& cell = cells[col[k]];
      if (cell.empty()) throw Error(at(k) + ": empty, where the row's other columns are not");
      const auto x = parse_number(cell, decimal, why);
      if (!x) throw Error(at(k) + ": '" + printable_text(cell.substr(0, 40)) + "' " + why);
      v[k] = *x * factor[k];
      if (!std::isfinite(v[k]) || (k == 0 && !std::isnan(first_t) && !std::isfinite(v[0] - first_t)))
        throw Error(at(k) + ": '" + printable_text(cell.substr(0, 40)) + "' is out of range");
      if (k == 0) {
        if (v[0] <= last_t) throw Error(at(0) + ": time does not increase");
        last_t = v[0];
        if (std::isnan(first_t)) first_t = v[0];
      }
    }
    decoder::Sample s;
    s.seq = static_cast<std::uint64_t>(out.count());
    s.t_s = v[0] - first_t;
    s.counts = {NAN, NAN, NAN};
    s.force_n = {v[1], v[2], v[3]};
    const auto F = links.implement_force(s.force_n[0], s.force_n[1], s.force_n[2]);
    s.draft_n = F.x;
    s.vertical_n = F.z;
    s.lateral_n = F.y;
    // Each force may be finite and their sum through the hitch not (1.7e308 N a link).
    for (const auto& [what, value] : {std::pair<const char*, double>{"draft", s.draft_n}, {"vertical force", s.vertical_n},
                                      {"lateral force", s.lateral_n}})
      if (!std::isfinite(value))
        throw Error(where + ":" + std::to_string(lines.line_no()) + ": the " + what + " from this row's link forces (" +
                    printable_text(cells[col[1]].substr(0, 40)) + ", " + printable_text(cells[col[2]].substr(0, 40)) + ", " +
                    printable_text(cells[col[3]].substr(0, 40)) + ") is out of range");
    out.pending().push_back(s);
    out.flush_if_full();
  }
  if (out.count() == 0) throw Error(where + ": a header but no data rows; nothing stored");
  decoder::DecodeCounters counters;
  counters.samples = static_cast<std::uint64_t>(out.count());
  r.summary = out.summary(counters, {0, 0, 0});
  require_finite_summary(r.summary, where);
  if (!r.started_at.empty()) store.set_started_at(r.run_id, r.started_at);
  store.finish_run(r.run_id, r.summary, store::RunState::complete);
  tx.commit();
  if (!opts.info.started_at.empty()) r.started_from = opts.started_from;
  else if (r.started_at.empty()) r.started_from = "the time of the import (no --started-at, and the file states no start)";
  r.started_at = store.get_run(r.run_id)->started_at;
  return r;
}

}  // namespace furrow::fieldlog
