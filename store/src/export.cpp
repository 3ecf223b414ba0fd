#include "furrow/store/export.hpp"

#include <cmath>
#include <cstdio>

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
  must_get(store, run_id);
  out << "seq,t_s,segment,count_top,count_left,count_right,force_top_n,force_left_n,force_right_n,"
         "draft_n,vertical_n\n";
  char buf[512];
  auto cnt = [](double c, char* b, std::size_t n) {
    if (std::isnan(c)) b[0] = '\0'; else std::snprintf(b, n, "%.17g", c);
    return b;
  };
  char c0[32], c1[32], c2[32];
  for (const auto& s : store.samples(run_id)) {
    std::snprintf(buf, sizeof buf, "%llu,%.6f,%u,%s,%s,%s,%.6f,%.6f,%.6f,%.6f,%.6f\n",
                  static_cast<unsigned long long>(s.seq), s.t_s, s.segment, cnt(s.counts[0], c0, 32),
                  cnt(s.counts[1], c1, 32), cnt(s.counts[2], c2, 32), s.force_n[0], s.force_n[1],
                  s.force_n[2], s.draft_n, s.vertical_n);
    out << buf;
  }
}

void export_h5(RunStore& store, std::int64_t run_id, const std::filesystem::path& path) {
  const RunRow run = must_get(store, run_id);
  const auto samples = store.samples(run_id);
  h5::File file(path, h5::File::Mode::create_truncate);
  const auto root = file.root();
  root.set_attr("format", std::string("furrow-run-export"));
  root.set_attr("format_version", std::int64_t{1});
  const auto g = root.create_group("run");
  g.set_attr("id", run.id);
  g.set_attr("name", run.info.name);
  g.set_attr("state", std::string(run_state_name(run.state)));
  g.set_attr("started_at", run.started_at);
  g.set_attr("source", run.info.source);
  g.set_attr("depth_setpoint_mm", run.info.depth_setpoint_mm);
  g.set_attr("speed_setpoint_mps", run.info.speed_setpoint_mps);
  g.set_attr("repeat", std::int64_t{run.info.repeat});
  if (run.summary.mean_draft_n) g.set_attr("mean_draft_n", *run.summary.mean_draft_n);
  if (run.summary.steady_start_s) g.set_attr("steady_start_s", *run.summary.steady_start_s);
  g.set_attr("layout_json", run.info.layout.dump());
  g.set_attr("calibration_json", run.info.calibration.dump());
  g.set_attr("geometry_json", run.info.geometry.dump());
  g.set_attr("counters_json", run.summary.counters.to_json().dump());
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
  sg.set_units({{"seq", "1"}, {"t_s", "s"}, {"t_utc_us", "us since 1970-01-01T00:00:00Z"}, {"counts", "1"},
                {"force_n", "N"}, {"draft_n", "N"}, {"vertical_n", "N"}});
  file.flush();
}

}  // namespace furrow::store
