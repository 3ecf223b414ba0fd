#include "furrow/store/export.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "furrow/common/utc_time.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::store {
namespace {
RunRow must_get(RunStore& store, std::int64_t id) {
  auto r = store.get_run(id);
  if (!r) throw Error(store.db().path() + ": no run with id " + std::to_string(id));
  return *r;
}
}  // namespace

void export_csv(RunStore& store, std::int64_t run_id, std::ostream& out) {
  const RunRow run = must_get(store, run_id);
  const std::int64_t start_us = utc_iso8601_to_unix_us(run.started_at);
  out << "seq,t_s,t_utc,segment,count_top,count_left,count_right,force_top_n,force_left_n,force_right_n,"
         "draft_n,vertical_n\n";
  char buf[512];
  auto cnt = [](double c, char* b, std::size_t n) {
    if (std::isnan(c)) b[0] = '\0'; else std::snprintf(b, n, "%.17g", c);
    return b;
  };
  char c0[32], c1[32], c2[32];
  for (const auto& s : store.samples(run_id)) {
    // The run's start plus t_s, to the microsecond; empty if the start is not a time (never so
    // for a run furrow stored).
    const std::string t_utc = start_us < 0 ? "" : utc_iso8601_us(start_us + std::llround(s.t_s * 1e6));
    std::snprintf(buf, sizeof buf, "%llu,%.6f,%s,%u,%s,%s,%s,%.6f,%.6f,%.6f,%.6f,%.6f\n",
                  static_cast<unsigned long long>(s.seq), s.t_s, t_utc.c_str(), s.segment, cnt(s.counts[0], c0, 32),
                  cnt(s.counts[1], c1, 32), cnt(s.counts[2], c2, 32), s.force_n[0], s.force_n[1],
                  s.force_n[2], s.draft_n, s.vertical_n);
    out << buf;
  }
}

namespace {

// The run's own attributes: what it is, its soil, its steady window, what it was decoded with.
void write_run_attrs(const h5::Group& g, const RunRow& run) {
  g.set_attr("id", run.id);
  g.set_text("name", run.info.name);
  g.set_text("state", std::string(run_state_name(run.state)));
  g.set_text("started_at", run.started_at);
  g.set_text("source", run.info.source);
  g.set_attr("depth_setpoint_mm", run.info.depth_setpoint_mm);
  g.set_attr("speed_setpoint_mps", run.info.speed_setpoint_mps);
  g.set_attr("repeat", std::int64_t{run.info.repeat});
  const auto& soil = run.info.soil;
  if (soil.moisture_pct) g.set_attr("soil_moisture_pct", *soil.moisture_pct);
  if (soil.porosity) g.set_attr("soil_porosity", *soil.porosity);
  if (soil.texture) g.set_text("soil_texture", *soil.texture);
  if (soil.notes) g.set_text("notes", *soil.notes);
  const auto& sum = run.summary;
  if (sum.mean_draft_n) g.set_attr("mean_draft_n", *sum.mean_draft_n);
  if (sum.steady_start_s) g.set_attr("steady_start_s", *sum.steady_start_s);
  if (sum.steady_end_s) g.set_attr("steady_end_s", *sum.steady_end_s);
  if (sum.steady_start_s) g.set_attr("steady_manual", std::int64_t{sum.steady_manual ? 1 : 0});
  g.set_text("layout_json", run.info.layout.dump());
  g.set_text("calibration_json", run.info.calibration.dump());
  g.set_text("geometry_json", run.info.geometry.dump());
  g.set_text("counters_json", sum.counters.to_json().dump());
  g.write("tare_zero_counts", std::vector<double>(sum.tare_zero_counts.begin(), sum.tare_zero_counts.end()));
  g.set_text_units("tare_zero_counts", "1");
}

// The link outages while the run was logged, one row each (none: datasets of no rows).
void write_gaps(const h5::Group& run_group, const std::vector<Gap>& gaps, std::int64_t start_us) {
  const auto g = run_group.create_group("gaps");
  std::vector<std::string> started, ended, reason;
  std::vector<double> start_s, duration;
  std::vector<std::int64_t> lost;
  for (const auto& gap : gaps) {
    started.push_back(gap.started_at);
    ended.push_back(gap.ended_at);
    reason.push_back(gap.reason);
    const auto us = utc_iso8601_to_unix_us(gap.started_at);
    start_s.push_back(us < 0 || start_us < 0 ? NAN : double(us - start_us) * 1e-6);
    duration.push_back(gap.duration_s);
    lost.push_back(gap.frames_lost);
  }
  g.write_texts("started_at", started);
  g.write_texts("ended_at", ended);
  g.write("start_s", start_s);
  g.write("duration_s", duration);
  g.write("frames_lost", lost);
  g.write_texts("reason", reason);
  g.set_text_units({{"start_s", "s"}, {"duration_s", "s"}, {"frames_lost", "1"}});
}

}  // namespace

void export_h5(RunStore& store, std::int64_t run_id, const std::filesystem::path& path) {
  const RunRow run = must_get(store, run_id);
  const auto samples = store.samples(run_id);
  h5::File file(path, h5::File::Mode::create_truncate);
  const auto root = file.root();
  root.set_text("format", std::string("furrow-run-export"));
  root.set_attr("format_version", std::int64_t{2});
  const auto g = root.create_group("run");
  write_run_attrs(g, run);
  const auto sg = g.create_group("samples");
  const std::size_t n = samples.size();
  // Absolute time beside the run-relative one: the run's start (to the millisecond since schema
  // v7's runs; whole seconds before) plus t_s, in microseconds since the Unix epoch, UTC.
  const std::int64_t start_us = utc_iso8601_to_unix_us(run.started_at);
  std::vector<std::int64_t> seq(n), t_utc(n);
  std::vector<double> t(n), draft(n), vert(n), counts(3 * n), forces(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    seq[i] = static_cast<std::int64_t>(samples[i].seq);
    t[i] = samples[i].t_s;
    t_utc[i] = start_us < 0 ? 0 : start_us + std::llround(samples[i].t_s * 1e6);
    draft[i] = samples[i].draft_n;
    vert[i] = samples[i].vertical_n;
    for (std::size_t k = 0; k < 3; ++k) {
      counts[3 * i + k] = samples[i].counts[k];
      forces[3 * i + k] = samples[i].force_n[k];
    }
  }
  sg.write("seq", seq);
  sg.write("t_s", t);
  sg.write("t_utc_us", t_utc);
  sg.write("counts", counts, {n, 3});
  sg.write("force_n", forces, {n, 3});
  sg.write("draft_n", draft);
  sg.write("vertical_n", vert);
  write_gaps(g, store.gaps(run_id), start_us);
  sg.set_text_units({{"seq", "1"}, {"t_s", "s"}, {"t_utc_us", "us since 1970-01-01T00:00:00Z"}, {"counts", "1"},
                {"force_n", "N"}, {"draft_n", "N"}, {"vertical_n", "N"}});
  file.flush();
}

}  // namespace furrow::store
