// The queue's overhead per job for a worker over HTTP (issue 28's aim: under 1 s on loopback):
// claim to first heartbeat, and last upload to done, through the real HTTP server with the
// worker routes on a real SQLite file, with a result file of --result-mb megabytes. No DEM:
// the runner's own time is not the queue's.
//   bench_worker_overhead [--jobs N] [--result-mb M]
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include <unistd.h>

#include <boost/asio/io_context.hpp>

#include "furrow/sim_result/pass_summary.hpp"
#include "support/pass_files.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_server.hpp"
#include "furrow/web/job_client.hpp"
#include "furrow/web/jobs_api.hpp"

using namespace furrow;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  int n = 20;
  double result_mb = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--jobs")) n = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--result-mb")) result_mb = std::atof(argv[i + 1]);
  }
  const auto dir = std::filesystem::temp_directory_path() / ("furrow-bench-worker-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "local");
  store::RunStore served(dir / "d.db"), setup(dir / "d.db");
  for (int k = 0; k < n; ++k) {
    jobs::SimParams p;
    p.depth_setpoint_mm = 150 + k;
    p.speed_setpoint_mps = 1;
    jobs::JobQueue(setup.db()).enqueue(p);
  }
  boost::asio::io_context io;
  web::Router router;
  web::add_jobs_routes(router, served);
  web::add_worker_routes(router, served, {dir / "results", std::size_t(1) << 30, std::chrono::seconds(15)});
  web::HttpServer server(io, "127.0.0.1", 0, router);
  std::thread thread([&] { io.run(); });
  web::HttpJobSource source(web::Endpoint::parse(server.url()), "bench", dir / "local");
  std::vector<double> first_beat, to_done;
  double uploaded_mb = 0;
  for (int k = 0; k < n; ++k) {
    const auto t0 = Clock::now();
    const auto job = source.claim();
    if (!job) break;
    source.heartbeat(*job, 0.01, "");
    const auto t1 = Clock::now();
    const auto path = dir / "local" / ("job-" + std::to_string(job->id) + ".h5");
    // A valid pass result (the worker API checks every upload), its eight
    // series at 64 bytes a record making up the size asked before compression.
    const auto records = std::size_t(result_mb * 1048576.0 / 64.0);
    testing::valid_pass_result(job->params.depth_setpoint_mm, job->params.speed_setpoint_mps, 3000, records).write(path);
    const auto bytes = std::filesystem::file_size(path);
    const auto t2 = Clock::now();
    const auto summary = simlink::PassResult::read(path, false).summary(path.string());
    source.complete(*job, {path.string(), simlink::PassJobSummary::of_replicas({summary}).to_json()});
    const auto t3 = Clock::now();
    first_beat.push_back(std::chrono::duration<double>(t1 - t0).count());
    to_done.push_back(std::chrono::duration<double>(t3 - t2).count());
    if (k == 0) std::printf("result file: %.1f MB (HDF5 deflates the curve)\n", double(bytes) / 1048576.0);
    if (k == 0) uploaded_mb = double(bytes) / 1048576.0;
  }
  auto stats = [](std::vector<double> v, const char* what) {
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    std::printf("%-34s mean %7.2f ms  median %7.2f ms  max %7.2f ms  (%zu jobs)\n", what, 1e3 * sum / double(v.size()),
                1e3 * v[v.size() / 2], 1e3 * v.back(), v.size());
  };
  stats(first_beat, "claim -> first heartbeat");
  char what[64];
  std::snprintf(what, sizeof what, "upload %.1f MB result -> done", uploaded_mb);
  stats(to_done, what);
  io.stop();
  thread.join();
  std::filesystem::remove_all(dir);
  return 0;
}
