// furrow runs / export: what is in the store.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/store/export.hpp"

namespace furrow::app {

void register_runs(CLI::App& app) {
  auto* cmd = app.add_subcommand("runs", "List stored runs with their counters and mean draft");
  auto db = std::make_shared<std::string>("furrow.db");
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--db", *db, "SQLite database")->capture_default_str();
  cmd->add_flag("--json", *json, "JSON array instead of a table");
  cmd->callback([=] {
    store::RunStore st(*db);
    const auto runs = st.list_runs();
    if (*json) {
      nlohmann::json arr = nlohmann::json::array();
      for (const auto& r : runs) arr.push_back(r.to_json());
      std::printf("%s\n", arr.dump(2).c_str());
      return;
    }
    // The start in the local time zone (TZ); --json has it in UTC, `started_at`.
    std::printf("%4s  %-16s %-19s %-9s %8s %6s %3s %8s %8s %6s %6s %6s %11s %9s\n", "id", "name", "started_local", "state",
                "depth_mm", "speed", "rep", "samples", "dur_s", "lost", "crc", "dup", "mean_draft_N",
                "steady_s");
    for (const auto& r : runs) {
      const auto& c = r.summary.counters;
      std::printf("%4lld  %-16.16s %-19s %-9s %8.0f %6.2f %3d %8lld %8.2f %6llu %6llu %6llu %11.1f %9.2f\n",
                  static_cast<long long>(r.id), r.info.name.c_str(), local_time_text(r.started_at, false).c_str(),
                  store::run_state_name(r.state),
                  r.info.depth_setpoint_mm, r.info.speed_setpoint_mps, r.info.repeat,
                  static_cast<long long>(r.summary.sample_count), r.summary.duration_s,
                  static_cast<unsigned long long>(c.frames_lost),
                  static_cast<unsigned long long>(c.crc_failures),
                  static_cast<unsigned long long>(c.duplicates), r.summary.mean_draft_n.value_or(NAN),
                  r.summary.steady_start_s.value_or(NAN));
    }
  });
}

void register_export(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "Write a run's samples as CSV or HDF5");
  auto db = std::make_shared<std::string>("furrow.db");
  auto format = std::make_shared<std::string>("csv");
  auto out = std::make_shared<std::string>();
  auto run = std::make_shared<std::int64_t>(0);
  cmd->add_option("RUN", *run, "Run id")->required();
  cmd->add_option("--db", *db, "SQLite database")->capture_default_str();
  cmd->add_option("--format", *format, "csv or h5")->check(CLI::IsMember({"csv", "h5"}))->capture_default_str();
  cmd->add_option("--out,-o", *out, "Output file (csv: default stdout; h5: required)");
  cmd->callback([=] {
    store::RunStore st(*db);
    if (*format == "h5") {
      if (out->empty()) throw Error("export --format h5 needs --out FILE");
      store::export_h5(st, *run, *out);
    } else if (out->empty() || *out == "-") {
      store::export_csv(st, *run, std::cout);
    } else {
      std::ofstream f(*out);
      if (!f) throw Error(*out + ": cannot open for writing");
      store::export_csv(st, *run, f);
    }
  });
}

}  // namespace furrow::app
