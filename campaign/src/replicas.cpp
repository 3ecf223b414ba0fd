// The replicas of one pass request (soil_calibration.hpp): their requests and files, and
// run_replicas, which runs them one after another or side by side, each concurrent pass in a
// thread of its own with its share of the cores (docs/calibration.md, "Replicas").
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/progress.hpp"
#include "furrow/jobs/job_files.hpp"

namespace furrow::campaign {

std::filesystem::path replica_file(const std::filesystem::path& out, int k) { return jobs::replica_path(out, k); }

simlink::SimRequest replica_request(const simlink::SimRequest& base, int k) {
  simlink::SimRequest r = base;
  // Replica k: the bed of seed + k / 2, mirrored along the travel for odd k. Two replicas share
  // one settled bed (met from either end); more need more beds.
  r.preset.bed.seed = base.preset.bed.seed + std::uint64_t(k / 2);
  r.preset.mirror_bed_along_travel = base.preset.mirror_bed_along_travel != (k % 2 == 1);
  r.out = replica_file(base.out, k);
  if (!base.checkpoint.empty()) r.checkpoint = replica_file(base.checkpoint, k);
  if (!base.resume_from.empty()) r.resume_from = replica_file(base.resume_from, k);
  return r;
}

simlink::PassJobSummary ReplicaSet::job_summary() const { return simlink::PassJobSummary::of_replicas(passes); }

ReplicaPlan replica_plan(int request_threads, int replicas, const ReplicaOptions& options) {
  const int cores = request_threads > 0 ? request_threads : std::max(1, omp_get_num_procs());
  int c = std::max(1, std::min(replicas, cores));
  if (options.concurrent > 0) c = std::min(c, options.concurrent);
  if (c == 1) return {1, request_threads};
  return {c, std::max(1, cores / c)};
}

namespace {

// run_subsoiler's progress gives the bed the first 0.3 of a pass (subsoiler_sim.cpp): when the
// beds are settled before the passes, each pass starts from there.
constexpr double kBedShare = 0.3;

// The replicas' progress: each replica's fraction, their mean to the base request's callback
// (never going back, from one thread at a time), one bar for them all when they run side by
// side on a terminal, and the stop once one of them has failed.
class CombinedProgress {
 public:
  CombinedProgress(const simlink::SimRequest& base, int replicas, bool one_bar)
      : base_(base.progress), fractions_(std::size_t(replicas), 0.0) {
    if (one_bar) bar_.emplace(std::to_string(replicas) + " replicas, " + std::to_string(int(base.depth_mm)) + " mm", 1.0);
  }
  void report_all(double fraction, const std::string& stage) {  // the beds, before the passes
    check();
    std::lock_guard lk(m_);
    for (double& f : fractions_) f = std::max(f, fraction);
    tell(stage);
  }
  void report(int k, double fraction, const std::string& stage) {
    check();
    std::lock_guard lk(m_);
    fractions_[std::size_t(k)] = std::max(fractions_[std::size_t(k)], fraction);
    tell(stage);
  }
  void done(int k) { report(k, 1.0, "done"); }
  // The first error stops the rest: their next report throws ReplicaAbandoned.
  void fail(std::exception_ptr e) {
    std::lock_guard lk(m_);
    if (!first_error_) first_error_ = e;
    failed_ = true;
  }
  bool failed() const { return failed_; }
  void finish() {
    if (first_error_) std::rethrow_exception(first_error_);
    if (bar_) bar_->finish();
  }

 private:
  void check() const {
    if (failed_) throw ReplicaAbandoned();
  }
  void tell(const std::string& stage) {  // under m_
    double sum = 0;
    for (double f : fractions_) sum += f;
    shown_ = std::max(shown_, sum / double(fractions_.size()));
    if (bar_) bar_->update(shown_);
    if (base_) base_(shown_, stage);
  }
  const simlink::ProgressFn& base_;
  std::mutex m_;
  std::vector<double> fractions_;  // guarded by m_
  double shown_ = 0;               // guarded by m_
  std::optional<ProgressBar> bar_;
  std::atomic<bool> failed_{false};
  std::exception_ptr first_error_;  // guarded by m_
};

// The beds the replicas to be run need that the cache does not hold yet, settled once each
// (with every thread) before the passes start, so that two replicas on one bed do not both
// settle it: the passes then load it from the cache. In a thread of its own, so that the
// caller's OpenMP thread count stays as it was.
void settle_beds(const std::vector<simlink::SimRequest>& rqs, const ReplicaOptions& options, int threads,
                 CombinedProgress& progress) {
  const auto cache = rqs[0].bed_cache_dir.empty() ? simlink::default_bed_cache_dir() : rqs[0].bed_cache_dir;
  std::map<std::string, simlink::BedSpec> needed;
  for (std::size_t k = 0; k < rqs.size(); ++k) {
    if (options.finished && options.finished(rqs[k], int(k))) continue;
    const std::string hash = rqs[k].preset.bed.hash();  // build_bed's cache file: <hash>.h5
    if (!std::filesystem::exists(cache / (hash + ".h5"))) needed.emplace(hash, rqs[k].preset.bed);
  }
  if (needed.empty()) return;
  std::exception_ptr error;
  std::thread t([&] {
    try {
      omp_set_num_threads(threads);
      int b = 0;
      for (const auto& [hash, spec] : needed) {
        const double begin = double(b++), count = double(needed.size());
        simlink::build_bed(spec, cache, threads, [&](double f, const std::string& stage) {
          progress.report_all(kBedShare * (begin + f) / count, "bed:" + stage);
        });
      }
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
  progress.report_all(kBedShare, "bed:done");
}

}  // namespace

ReplicaSet run_replicas(const simlink::SimRequest& base, int replicas, const ReplicaRunner& run_one,
                        const ReplicaOptions& options) {
  if (replicas < 1) throw Error("replicas: must be >= 1");
  const ReplicaPlan plan = replica_plan(base.threads, replicas, options);
  const bool side_by_side = plan.concurrent > 1;
  CombinedProgress progress(base, replicas, side_by_side && base.progress_bar);
  std::vector<simlink::SimRequest> rqs;
  for (int k = 0; k < replicas; ++k) {
    simlink::SimRequest r = replica_request(base, k);
    r.threads = plan.threads_each;
    // Side by side, one bar per pass would garble the terminal: run_replicas draws one.
    if (side_by_side) r.progress_bar = false;
    r.progress = [&progress, k](double f, const std::string& stage) { progress.report(k, f, stage); };
    rqs.push_back(std::move(r));
  }
  ReplicaSet set;
  set.passes.resize(std::size_t(replicas));
  auto run = [&](int k) {
    const simlink::SimRequest& r = rqs[std::size_t(k)];
    set.passes[std::size_t(k)] = run_one ? run_one(r, k) : simlink::PassSummary(simlink::run_subsoiler(r));
    set.passes[std::size_t(k)].file = r.out.string();
    progress.done(k);
  };
  if (!side_by_side) {
    for (int k = 0; k < replicas; ++k) run(k);
  } else {
    settle_beds(rqs, options, base.threads > 0 ? base.threads : std::max(1, omp_get_num_procs()), progress);
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    auto work = [&] {
      // OpenMP's thread count is this thread's own (run_subsoiler sets it too, from r.threads).
      omp_set_num_threads(plan.threads_each);
      for (int k = next++; k < replicas && !progress.failed(); k = next++) {
        try {
          run(k);
        } catch (...) {
          progress.fail(std::current_exception());
        }
      }
    };
    try {
      for (int c = 0; c < plan.concurrent; ++c) pool.emplace_back(work);
    } catch (...) {  // no thread to be had: those started stop at their next report
      progress.fail(std::current_exception());
    }
    for (auto& t : pool) t.join();
  }
  progress.finish();
  std::vector<double> means;
  for (const auto& p : set.passes)
    means.push_back(p.steady_mean_n), set.levels_off = set.levels_off && p.levels_off;
  const auto ms = analysis::mean_and_sd(means);
  set.mean_n = ms.mean;
  set.spread_n = ms.sd;
  return set;
}

}  // namespace furrow::campaign
