// How long the report pages take to generate, from the SQLite file to the HTML string: a depth
// report for one run of 30 000 samples (5 min at 100 Hz) with a simulated curve of 800 points,
// and the same with two such runs (the study's two repeats), the summary page, and the whole
// self-contained report. The aim (issue 7): under 50 ms for the 30 000-sample depth report.
//
//   build/release/bench/web/bench_report --benchmark_repetitions=3
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "furrow/web/report.hpp"
#include "web/fixtures.hpp"

using namespace furrow;

namespace {

struct Db {
  std::filesystem::path dir;
  std::unique_ptr<store::RunStore> st;
  Db() {
    dir = std::filesystem::temp_directory_path() / ("furrow-bench-report-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    st = std::make_unique<store::RunStore>(dir / "b.db");
    for (int rep = 1; rep <= 2; ++rep) {
      testing::FieldCurveSpec f;
      f.depth_mm = rep == 1 ? 220 : 260;  // 220 mm: one run; 260 mm: the second and third below
      f.repeat = 1;
      f.duration_s = 300;  // 30 000 samples
      f.seed = static_cast<unsigned>(rep);
      testing::add_field_run(*st, f);
    }
    testing::FieldCurveSpec g;
    g.depth_mm = 260;
    g.repeat = 2;
    g.duration_s = 300;
    g.seed = 7;
    testing::add_field_run(*st, g);
    for (double d : {220.0, 260.0}) {
      testing::SimCurveSpec s;
      s.depth_mm = d;
      testing::add_done_job(*st, s, (dir / ("sim-" + std::to_string(int(d)) + ".h5")).string());
    }
  }
  ~Db() {
    st.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

Db& db() {
  static Db d;
  return d;
}

void BM_DepthPage_OneRun30kSamples(benchmark::State& state) {
  auto& st = *db().st;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto html = web::depth_page(st, 220, web::XAxis::time, {});
    bytes = html.size();
    benchmark::DoNotOptimize(html.data());
  }
  state.counters["html_bytes"] = double(bytes);
}
BENCHMARK(BM_DepthPage_OneRun30kSamples)->Unit(benchmark::kMillisecond);

void BM_DepthPage_TwoRuns30kSamplesEach(benchmark::State& state) {
  auto& st = *db().st;
  for (auto _ : state) benchmark::DoNotOptimize(web::depth_page(st, 260, web::XAxis::distance, {}).data());
}
BENCHMARK(BM_DepthPage_TwoRuns30kSamplesEach)->Unit(benchmark::kMillisecond);

void BM_SummaryPage(benchmark::State& state) {
  auto& st = *db().st;
  for (auto _ : state) benchmark::DoNotOptimize(web::summary_page(st, {}, {}).data());
}
BENCHMARK(BM_SummaryPage)->Unit(benchmark::kMillisecond);

void BM_ReportDocument(benchmark::State& state) {
  auto& st = *db().st;
  for (auto _ : state) benchmark::DoNotOptimize(web::report_document(st, {}, web::XAxis::time).data());
}
BENCHMARK(BM_ReportDocument)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
