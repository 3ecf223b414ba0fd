#include "furrow/fieldlog/replay.hpp"

#include <algorithm>
#include <array>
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

ReplayResult import_csv(store::RunStore& store, const std::filesystem::path& csv, ReplayOptions opts,
                        const CsvMapping& mapping) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw Error(csv.string() + ": cannot open for reading");
  if (opts.info.source.empty()) opts.info.source = "csv:" + csv.string();
  return import_csv(store, in, csv.string(), std::move(opts), mapping);
}

ReplayResult import_csv(store::RunStore& store, std::istream& in, const std::string& where, ReplayOptions opts,
                        const CsvMapping& mapping) {
  fill_config_json(opts);
  // Every line is decoded to UTF-8 on the way in: the messages below echo cells.
  TextLines lines(in, where, mapping.encoding);
  std::string line;
  const auto is_comment = [](const std::string& l) { return l.empty() || l[0] == '#'; };
  const std::array<const CsvColumn*, 4> columns{&mapping.time, &mapping.top_link, &mapping.left_pin, &mapping.right_pin};
  const auto quoted_names = [&](auto&& which) {
    std::string s;
    for (std::size_t k = 0; k < 4; ++k)
      if (which(k)) s += (s.empty() ? "'" : ", '") + columns[k]->names.front() + "'";
    return s;
  };

  // Header: the first line naming all four columns, so that the columns may come in any order and
  // the lines catman writes about the export before it are passed over.
  std::array<std::size_t, 4> col{};
  std::array<std::string, 4> file_unit;  // as the header or the units row states it
  std::array<std::size_t, 4> unit_line{};
  char delimiter = 0;
  bool header = false, any_line = false;
  std::size_t closest_line = 0, closest_found = 0;
  std::array<bool, 4> closest_has{};
  while (!header && lines.next(line)) {
    if (is_comment(line)) continue;
    any_line = true;
    const char d = mapping.delimiter ? mapping.delimiter : detect_delimiter(line);
    const auto cells = split_cells(line, d);
    std::array<std::size_t, 4> c;
    c.fill(cells.size());
    std::array<std::string, 4> u;
    std::size_t found = 0;
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t i = 0; i < cells.size() && c[k] == cells.size(); ++i)
        if (std::find(c.begin(), c.begin() + k, i) == c.begin() + k && columns[k]->matches(cells[i], u[k])) {
          c[k] = i;
          ++found;
        }
    if (found == 4) {
      header = true;
      col = c;
      file_unit = u;
      delimiter = d;
      unit_line.fill(lines.line_no());
    } else if (found > closest_found) {
      closest_found = found;
      closest_line = lines.line_no();
      for (std::size_t k = 0; k < 4; ++k) closest_has[k] = c[k] < cells.size();
    }
  }
  if (!any_line) throw Error(where + ": empty file, expected a header line");
  if (!header) {
    std::string msg = where + ": no header line: no line names all of " + quoted_names([](std::size_t) { return true; }) +
                      " (the columns of " + mapping.where +
                      (mapping.is_default() ? "; --mapping names another logger's)" : ")");
    if (closest_found > 0)
      msg += "; the closest, line " + std::to_string(closest_line) + ", has no " +
             quoted_names([&](std::size_t k) { return !closest_has[k]; });
    throw Error(msg);
  }
  const auto decimal = resolve_decimal(mapping.decimal, delimiter);
  const auto column_at = [&](std::size_t k, std::size_t line_no) {
    return where + ":" + std::to_string(line_no) + ": column " + std::to_string(col[k] + 1) + " (" +
           columns[k]->names.front() + ")";
  };

  // A units row may follow the header (catman's "s";"kN";...): no mapped cell of it is a number.
  std::string why;
  bool have_row = false;
  while (lines.next(line)) {
    if (is_comment(line)) continue;
    const auto cells = split_cells(line, delimiter);
    bool any = false, numbers = false;
    for (std::size_t k = 0; k < 4; ++k)
      if (col[k] < cells.size() && !cells[col[k]].empty()) {
        any = true;
        numbers = numbers || parse_number(cells[col[k]], decimal, why);
      }
    if (!any || numbers) {
      have_row = true;  // the first data row
      break;
    }
    for (std::size_t k = 0; k < 4; ++k) {
      if (col[k] >= cells.size()) continue;
      std::string u = cells[col[k]];
      if (u.size() >= 2 && ((u.front() == '[' && u.back() == ']') || (u.front() == '(' && u.back() == ')')))
        u = trim_blanks(std::string_view(u).substr(1, u.size() - 2));
      if (u.empty()) continue;
      if (!file_unit[k].empty() && file_unit[k] != u)
        throw Error(column_at(k, lines.line_no()) + ": the units row says '" + to_valid_utf8(u.substr(0, 40)) +
                    "', the header '" + file_unit[k] + "'");
      file_unit[k] = u;
      unit_line[k] = lines.line_no();
    }
    break;
  }
  std::array<double, 4> factor{};
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& c = *columns[k];
    std::string unit = file_unit[k];
    if (!unit.empty()) {
      if (!unit_factor(c.quantity, unit))
        throw Error(column_at(k, unit_line[k]) + ": unknown unit '" + to_valid_utf8(unit.substr(0, 40)) + "' (" +
                    (c.quantity == Quantity::time ? "time" : "force") + " units furrow knows: " + known_units(c.quantity) + ")");
      if (!c.unit.empty() && c.unit != unit)
        throw Error(column_at(k, unit_line[k]) + ": the file says '" + unit + "', " + mapping.where + " says '" + c.unit + "'");
    } else {
      unit = c.unit.empty() ? (c.quantity == Quantity::time ? "s" : "N") : c.unit;
    }
    factor[k] = *unit_factor(c.quantity, unit) * c.scale;
  }

  const auto links = opts.geometry.links_at(opts.info.depth_setpoint_mm);
  if (opts.info.source.empty()) opts.info.source = "csv:" + where;
  ReplayResult r;
  sql::Transaction tx(store.db());
  r.run_id = store.create_run(opts.info, store::RunState::open);
  store::SampleAppender out(store, r.run_id);
  double first_t = NAN, last_t = -INFINITY;
  for (; have_row || lines.next(line); have_row = false) {
    if (is_comment(line)) continue;
    const auto cells = split_cells(line, delimiter);
    // A row with no value in any mapped cell is no sample: Dewesoft ends its exports with them.
    bool any = false;
    for (std::size_t k = 0; k < 4; ++k) any = any || (col[k] < cells.size() && !cells[col[k]].empty());
    if (!any) continue;
    std::array<double, 4> v{};
    for (std::size_t k = 0; k < 4; ++k) {
      if (col[k] >= cells.size()) throw Error(column_at(k, lines.line_no()) + " missing");
      const std::string& cell = cells[col[k]];
      if (cell.empty()) throw Error(column_at(k, lines.line_no()) + ": empty, where the row's other columns are not");
      const auto x = parse_number(cell, decimal, why);
      if (!x) throw Error(column_at(k, lines.line_no()) + ": '" + to_valid_utf8(cell.substr(0, 40)) + "' " + why);
      v[k] = *x * factor[k];
      if (!std::isfinite(v[k]) || (k == 0 && !std::isnan(first_t) && !std::isfinite(v[0] - first_t)))
        throw Error(column_at(k, lines.line_no()) + ": '" + to_valid_utf8(cell.substr(0, 40)) + "' is out of range");
      if (k == 0) {
        if (v[0] <= last_t) throw Error(column_at(0, lines.line_no()) + ": time does not increase");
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
    out.pending().push_back(s);
    out.flush_if_full();
  }
  if (out.count() == 0) throw Error(where + ": a header but no data rows; nothing stored");
  decoder::DecodeCounters counters;
  counters.samples = static_cast<std::uint64_t>(out.count());
  r.summary = out.summary(counters, {0, 0, 0});
  store.finish_run(r.run_id, r.summary, store::RunState::complete);
  tx.commit();
  return r;
}

}  // namespace furrow::fieldlog
