// furrow collector-sim: a synthetic collector stream in the default frame.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "commands.hpp"
#include "config_files.hpp"
#include "furrow/common/error.hpp"
#include "furrow/daq/collector_sim.hpp"

namespace furrow::app {

void register_collector_sim(CLI::App& app) {
  auto* cmd = app.add_subcommand("collector-sim", "Write a synthetic hitch collector byte stream");
  struct Args {
    daq::CollectorSimOptions o;
    double mean = -1, restart_at = -1;
    std::string out = "-", truth, calibration, geometry;
    bool realtime = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--rate-hz", a->o.rate_hz, "Sample rate")->capture_default_str();
  cmd->add_option("--duration-s", a->o.duration_s, "Length of the run")->capture_default_str();
  cmd->add_option("--depth-mm", a->o.depth_setpoint_mm, "Depth set-point")->capture_default_str();
  cmd->add_option("--mean-draft-n", a->mean, "Steady mean draft (default: the study's field mean at the depth)");
  cmd->add_option("--peak-to-peak-n", a->o.peak_to_peak_at_220_n, "Fluctuation at 220 mm, scaled with the mean")->capture_default_str();
  cmd->add_option("--tare-s", a->o.tare_s, "Implement lifted at the start")->capture_default_str();
  cmd->add_option("--entry-s", a->o.entry_s, "Time for the tool to reach depth")->capture_default_str();
  cmd->add_option("--seed", a->o.seed, "Random seed")->capture_default_str();
  cmd->add_option("--seq-start", a->o.seq_start, "First sequence number")->capture_default_str();
  cmd->add_option("--clock-start-us", a->o.clock_start_us, "First collector clock value")->capture_default_str();
  cmd->add_option("--restart-at-s", a->restart_at, "The collector restarts at this time");
  cmd->add_option("--noise-bursts", a->o.noise_bursts, "Bursts of garbage bytes between frames");
  cmd->add_option("--crc-errors", a->o.crc_errors, "Frames with a flipped bit");
  cmd->add_option("--drop", a->o.drops, "Frames not sent");
  cmd->add_option("--duplicate", a->o.duplicates, "Frames sent twice");
  cmd->add_option("--unknown-type", a->o.unknown_type, "Status frames of another type");
  cmd->add_flag("--status-numbered-apart", a->o.status_numbered_apart,
                "Status frames carry their own counter instead of the samples' next number");
  cmd->add_option("--calibration", a->calibration, "Calibration JSON (default: built in)");
  cmd->add_option("--geometry", a->geometry, "Hitch geometry JSON (default: built in)");
  cmd->add_option("--out,-o", a->out, "Output file, - for stdout")->capture_default_str();
  cmd->add_option("--truth", a->truth, "Write what was generated and injected as JSON");
  cmd->add_flag("--realtime", a->realtime, "Pace the output at the sample rate");
  cmd->callback([a] {
    if (a->mean >= 0) a->o.mean_draft_n = a->mean;
    if (a->restart_at >= 0) a->o.restart_at_s = a->restart_at;
    daq::CollectorSim sim(a->o, calibration_or_default(a->calibration), geometry_or_default(a->geometry));
    std::FILE* out = a->out == "-" ? stdout : std::fopen(a->out.c_str(), "wb");
    if (!out) throw Error(a->out + ": cannot open for writing");
    std::vector<std::uint8_t> buf;
    const auto start = std::chrono::steady_clock::now();
    std::size_t i = 0;
    for (;;) {
      buf.clear();
      const bool more = sim.next(buf);
      if (!buf.empty() && std::fwrite(buf.data(), 1, buf.size(), out) != buf.size())
        throw Error(a->out + ": write failed");
      if (!more) break;
      ++i;
      if (a->realtime) {
        std::fflush(out);
        std::this_thread::sleep_until(start + std::chrono::duration<double>(static_cast<double>(i) * sim.period_s()));
      }
    }
    if (out != stdout) std::fclose(out); else std::fflush(out);
    if (!a->truth.empty()) {
      std::ofstream t(a->truth);
      t << sim.truth().dump(2) << "\n";
      if (!t) throw Error(a->truth + ": write failed");
    }
  });
}

}  // namespace furrow::app
