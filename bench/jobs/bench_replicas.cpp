// Replicas one after another against side by side (campaign::run_replicas, docs/calibration.md
// "Replicas"): the wall time of the same replica set run both ways, its bed settled and cached
// first so that neither run pays for it, and whether the two give the same figures.
//
//   bench_replicas [--preset test] [--depth-mm 150] [--travel-m 0.5] [--replicas 2] [--threads 2]
//                  [--bed-cache DIR] [--out-dir DIR] [--first sequential|side-by-side]
#include <omp.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "furrow/campaign/soil_calibration.hpp"

using namespace furrow;

namespace {

struct Args {
  std::string preset = "test", bed_cache, out_dir = "bench-replicas";
  double depth_mm = 150, travel_m = 0.5;
  int replicas = 2, threads = 2;
  bool side_by_side_first = false;  // --first side-by-side (the other order, to see drift in the machine's load)
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--preset") a.preset = v;
    else if (k == "--depth-mm") a.depth_mm = std::atof(v.c_str());
    else if (k == "--travel-m") a.travel_m = std::atof(v.c_str());
    else if (k == "--replicas") a.replicas = std::atoi(v.c_str());
    else if (k == "--threads") a.threads = std::atoi(v.c_str());
    else if (k == "--bed-cache") a.bed_cache = v;
    else if (k == "--out-dir") a.out_dir = v;
    else if (k == "--first") a.side_by_side_first = v == "side-by-side";
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      std::exit(2);
    }
  }
  return a;
}

struct Timing {
  double wall_s = 0, cpu_s = 0;  // cpu: the process's, every thread (cpu / wall: the cores it had)
};

Timing timed(const simlink::SimRequest& rq, int replicas, int concurrent, campaign::ReplicaSet& out) {
  campaign::ReplicaOptions o;
  o.concurrent = concurrent;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  out = campaign::run_replicas(rq, replicas, {}, o);
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), double(std::clock() - c0) / CLOCKS_PER_SEC};
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args a = parse(argc, argv);
    simlink::SimRequest rq;
    rq.depth_mm = a.depth_mm;
    rq.preset = simlink::SimPreset::load(a.preset);
    rq.preset.travel_m = a.travel_m;
    rq.bed_cache_dir = a.bed_cache.empty() ? simlink::default_bed_cache_dir() : std::filesystem::path(a.bed_cache);
    rq.threads = a.threads;
    // Every bed the replicas use, settled now (outside the timings).
    omp_set_num_threads(a.threads);
    for (int k = 0; k < a.replicas; k += 2) simlink::build_bed(campaign::replica_request(rq, k).preset.bed, rq.bed_cache_dir, a.threads);
    std::filesystem::create_directories(a.out_dir);
    const auto plan = campaign::replica_plan(a.threads, a.replicas);
    campaign::ReplicaSet seq, par;
    simlink::SimRequest rq_seq = rq, rq_par = rq;
    rq_seq.out = std::filesystem::path(a.out_dir) / "sequential.h5";
    rq_par.out = std::filesystem::path(a.out_dir) / "side-by-side.h5";
    Timing t_seq, t_par;
    if (a.side_by_side_first) t_par = timed(rq_par, a.replicas, 0, par);
    t_seq = timed(rq_seq, a.replicas, 1, seq);
    if (!a.side_by_side_first) t_par = timed(rq_par, a.replicas, 0, par);
    bool same = seq.passes.size() == par.passes.size();
    for (std::size_t k = 0; same && k < seq.passes.size(); ++k)
      same = seq.passes[k].steady_mean_n == par.passes[k].steady_mean_n && seq.passes[k].samples == par.passes[k].samples;
    std::printf("preset %s, %g m at %g mm, %d replicas, %d threads\n", a.preset.c_str(), a.travel_m, a.depth_mm, a.replicas,
                a.threads);
    std::printf("one after another (%d threads a pass): %.2f s wall, %.2f s cpu\n", a.threads, t_seq.wall_s, t_seq.cpu_s);
    std::printf("side by side (%d at once, %d thread%s each): %.2f s wall, %.2f s cpu\n", plan.concurrent, plan.threads_each,
                plan.threads_each == 1 ? "" : "s", t_par.wall_s, t_par.cpu_s);
    std::printf("speed-up %.2fx; the same steady means: %s (%.1f N, %.1f N)\n", t_seq.wall_s / t_par.wall_s,
                same ? "yes" : "NO", seq.mean_n, par.mean_n);
    return same ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_replicas: %s\n", e.what());
    return 1;
  }
}
