// Decode throughput (frames/s on one core) and replay into SQLite (samples/s).
//   build/release/bench/decoder/bench_decoder
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/frame_encoder.hpp"
#include "furrow/decoder/sample.hpp"
#include "furrow/fieldlog/replay.hpp"
#include "furrow/store/run_store.hpp"

#include <fstream>

using namespace furrow;

namespace {

// One million frames of the default layout, as a recording would hold them.
const std::vector<std::uint8_t>& recording() {
  static const std::vector<std::uint8_t> bytes = [] {
    std::vector<std::uint8_t> b;
    const auto& L = decoder::FrameLayout::builtin_default();
    std::mt19937 rng(1);
    for (std::uint64_t i = 0; i < 1'000'000; ++i)
      decoder::encode_frame(L, {1, i, i * 10000, {double(rng() % 100000), -double(rng() % 100000), double(rng() % 5000)}}, b);
    return b;
  }();
  return bytes;
}

void BM_DecodeFrames(benchmark::State& state) {
  const auto& bytes = recording();
  const std::size_t chunk = static_cast<std::size_t>(state.range(0));
  std::vector<decoder::Frame> out;
  out.reserve(chunk / 23 + 2);
  std::uint64_t frames = 0;
  for (auto _ : state) {
    decoder::FrameDecoder dec(decoder::FrameLayout::builtin_default());
    for (std::size_t p = 0; p < bytes.size(); p += chunk) {
      out.clear();
      dec.feed({bytes.data() + p, std::min(chunk, bytes.size() - p)}, out);
      benchmark::DoNotOptimize(out.data());
    }
    frames += dec.counters().samples;
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
// 4 KiB is what a serial read returns; 64 KiB what replay reads from a file.
BENCHMARK(BM_DecodeFrames)->Arg(4096)->Arg(65536)->Unit(benchmark::kMillisecond);

void BM_DecodeCalibrateDraft(benchmark::State& state) {
  const auto& bytes = recording();
  std::vector<decoder::Frame> frames;
  std::vector<decoder::Sample> samples;
  std::uint64_t n = 0;
  for (auto _ : state) {
    decoder::FrameDecoder dec(decoder::FrameLayout::builtin_default());
    decoder::SampleBuilder b(decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default().links_at(220));
    for (std::size_t p = 0; p < bytes.size(); p += 65536) {
      frames.clear();
      samples.clear();
      dec.feed({bytes.data() + p, std::min<std::size_t>(65536, bytes.size() - p)}, frames);
      for (const auto& f : frames) b.push(f, samples);
      benchmark::DoNotOptimize(samples.data());
    }
    n += dec.counters().samples;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeCalibrateDraft)->Unit(benchmark::kMillisecond);

void BM_ReplayIntoSqlite(benchmark::State& state) {
  // Samples from the collector simulator, inserted as replay does: one transaction, one
  // prepared statement, into a real database file on disk.
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<decoder::Sample> samples(n);
  for (std::size_t i = 0; i < n; ++i) {
    samples[i].seq = i;
    samples[i].t_s = static_cast<double>(i) * 0.01;
    samples[i].counts = {1200.0 + double(i % 97), -800.0 + double(i % 89), 350.0 + double(i % 83)};
    samples[i].force_n = {-1500.0 + double(i % 11), 3100.0 - double(i % 7), 2900.0 + double(i % 5)};
    samples[i].draft_n = 4294.3 + double(i % 13);
    samples[i].vertical_n = 1038.7;
  }
  const auto path = std::filesystem::temp_directory_path() / "furrow-bench-replay.db";
  std::uint64_t total = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + ext);
    store::RunStore st(path);
    store::RunInfo info;
    info.name = "bench";
    info.source = "bench";
    info.layout = info.calibration = info.geometry = nlohmann::json::object();
    state.ResumeTiming();
    sql::Transaction tx(st.db());
    const auto id = st.create_run(info);
    st.append_samples(id, samples);
    tx.commit();
    total += n;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + ext);
}
BENCHMARK(BM_ReplayIntoSqlite)->Arg(360'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReplayRecordingEndToEnd(benchmark::State& state) {
  // The whole of `furrow replay`: a one-hour collector-sim recording at 100 Hz read from a
  // file, decoded, calibrated, resolved into draft, summarised and stored.
  const auto dir = std::filesystem::temp_directory_path();
  const auto rec = dir / "furrow-bench-recording.bin";
  daq::CollectorSimOptions so;
  so.duration_s = 3600;
  daq::CollectorSim sim(so, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  {
    std::vector<std::uint8_t> bytes;
    while (sim.next(bytes)) {}
    std::ofstream(rec, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  const auto db = dir / "furrow-bench-replay2.db";
  std::uint64_t total = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + ext);
    store::RunStore st(db);
    fieldlog::ReplayOptions o{.info = {}, .layout = decoder::FrameLayout::builtin_default(),
                           .calibration = decoder::Calibration::builtin_default(),
                           .geometry = decoder::HitchGeometry::builtin_default()};
    o.info.name = "bench";
    o.info.depth_setpoint_mm = 220;
    o.info.speed_setpoint_mps = 1;
    state.ResumeTiming();
    total += static_cast<std::uint64_t>(fieldlog::replay_recording(st, rec.string(), o).summary.sample_count);
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + ext);
  std::filesystem::remove(rec);
}
BENCHMARK(BM_ReplayRecordingEndToEnd)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
