// furrow serve: the field-logging daemon (source, journal, decoder, store, HTTP API).
#include <sys/resource.h>

#include <cstdio>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include "commands.hpp"
#include "config_files.hpp"
#include "service_notify.hpp"
#include "furrow/campaign/follow_ups.hpp"
#include "furrow/campaign/sim_worker.hpp"
#include "furrow/campaign/slurm_executor.hpp"
#include "furrow/common/sandbox.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/common/text.hpp"
#include "furrow/fieldlog/field_logger.hpp"
#include "furrow/store/sqlite.hpp"
#include "furrow/outputs/registry.hpp"
#include "furrow/web/http_server.hpp"
#include "furrow/web/jobs_api.hpp"
#include "furrow/web/logger_api.hpp"
#include "furrow/web/report.hpp"

namespace furrow::app {
namespace {
constexpr const char* api_token_credential = "furrow-api-token";

// The soft file limit up to the hard one (systemd gives services 1024 soft): connections are
// capped below whatever it ends as (http.max_connections), so it bounds, never breaks, them.
void raise_file_limit() {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) == 0 && r.rlim_cur < r.rlim_max) {
    r.rlim_cur = r.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &r);
  }
}

// The command line's flags over the config file's settings; a flag given twice counts once,
// the last one (the unit's ExecStart passes --config, and $FURROW_SERVE_ARGS may repeat it).
struct ServeArgs {
  std::string config, source, db, journal_dir, address, token, token_file, layout, calibration, geometry, soil_calibration;
  int port = -1;
  bool no_worker = false, integrity_check = false;
};

ServeConfig serve_config_of(const ServeArgs& a) {
  ServeConfig cfg = a.config.empty() ? ServeConfig{} : ServeConfig::read(read_json_file(a.config), a.config);
  if (!a.source.empty()) cfg.source = a.source;
  if (!a.db.empty()) cfg.database = a.db;
  if (!a.journal_dir.empty()) cfg.journal_dir = a.journal_dir;
  if (!a.address.empty()) cfg.http.address = a.address;
  if (a.port >= 0) cfg.http.port = a.port;
  if (!a.token.empty())
    throw Error("--token: a token on the command line shows in ps to every user of the machine; put it in a file "
                "(--token-file FILE, or http.token_file in the config) or in the environment ($FURROW_TOKEN)");
  if (!a.token_file.empty()) cfg.http.token = read_secret(a.token_file, nullptr, "the API token (--token-file)");
  // Under systemd, LoadCredential=furrow-api-token (packaging/furrow.service) passes the file.
  if (!cfg.http.token) cfg.http.token = read_credential(api_token_credential, "the API token (credential furrow-api-token)");
  if (!cfg.http.token) cfg.http.token = read_secret("", "FURROW_TOKEN", "the API token");
  if (!a.layout.empty()) cfg.layout = a.layout;
  if (!a.calibration.empty()) cfg.calibration = a.calibration;
  if (!a.geometry.empty()) cfg.geometry = a.geometry;
  if (a.no_worker) cfg.run_worker = false;
  if (!a.soil_calibration.empty()) {
    if (a.soil_calibration != "auto" && a.soil_calibration != "off") throw Error("--soil-calibration: must be auto or off");
    cfg.soil_calibration.mode = a.soil_calibration;
  }
  if (a.integrity_check) cfg.integrity_check = true;
  cfg.validate(a.config.empty() ? "command line" : a.config);
  return cfg;
}

// Runs the io loop until a stop: a handler that throws (a source callback, a timer, a request
// the HTTP layer did not catch) must not end the logging; the loop reports it and runs on.
void run_until_stopped(boost::asio::io_context& io) {
  for (;;) {
    try {
      io.run();
      return;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%sfurrow serve: error: an event handler failed and was skipped: %s\n", journal_prefix(3),
                   to_valid_utf8(e.what()).c_str());
    } catch (...) {
      std::fprintf(stderr, "%sfurrow serve: error: an event handler failed and was skipped\n", journal_prefix(3));
    }
  }
}

void serve(const ServeConfig& cfg) {
  // The database's group may read it when the daemon is stopped too (sql::Database).
  sql::Database::keep_wal_files_on_close();
  boost::asio::io_context io;
  // Outputs: each queues what was committed and sends it on its own thread. Made before the
  // logger, so that they outlive every commit the logger makes (down to its destructor).
  std::vector<std::pair<std::string, std::unique_ptr<outputs::Output>>> outs;
  for (const auto name : outputs::output_names())
    if (const auto it = cfg.outputs.find(std::string(name)); it != cfg.outputs.end())
      outs.emplace_back(it->first, outputs::make_output(it->first, it->second));
  fieldlog::FieldLogger logger(io, cfg);
  // A finished run queues the simulation at its depth (the daemon's wiring, not the logger's).
  if (cfg.queue_simulations)
    logger.on_run_finished([&logger, &cfg](const store::RunRow& run) {
      if (cfg.soil_calibration.automatic())
        campaign::queue_calibrated_work_for(logger.store(), run, cfg.preset(), cfg.soil_calibration);
      else
        campaign::queue_simulation_for(logger.store(), run, cfg.preset());
    });
  for (const auto& [name, out] : outs) logger.add_output(name, *out);
  logger.start();
  web::Router router;
  const web::HttpServer* http_server = nullptr;  // made once the routes are
  web::add_logger_routes(router, logger, [&http_server] {
    return http_server ? nlohmann::json{{"http", http_server->status()}} : nlohmann::json::object();
  });
  web::add_jobs_routes(router, logger.store());
  // The executor: the daemon's own worker, or Slurm (made once the server's address is known).
  std::unique_ptr<campaign::SlurmExecutor> slurm;
  router.add(web::http::verb::get, "/api/executor", [&slurm](const web::Request&) {
    return web::Response::json(slurm ? slurm->status() : nlohmann::json{{"type", "local"}});
  });
  web::add_worker_routes(router, logger.store(),
                         {cfg.result_dir, std::size_t(cfg.worker_upload_limit_mb) << 20, std::chrono::seconds(cfg.worker_stale_after_s),
                          web::checker_in_child(self_executable())});
  web::add_report_routes(router, logger.store());
  raise_file_limit();
  web::HttpServer server(io, cfg.http.address, static_cast<unsigned short>(cfg.http.port), router, cfg.http.token,
                         cfg.http.limits());
  http_server = &server;
  std::printf("%sfurrow serve: listening on %s (source %s, database %s)\n", journal_prefix(6), server.url().c_str(),
              cfg.source.empty() ? "none" : cfg.source.c_str(), cfg.database.c_str());
  std::fflush(stdout);
  ServiceNotifier service(io);
  service.ready_when_serving("listening on " + server.url());
  // The simulation worker on its own thread; the io thread above keeps serving meanwhile.
  std::unique_ptr<campaign::BackgroundWorker> worker;
  if (cfg.run_worker) worker = std::make_unique<campaign::BackgroundWorker>(campaign::serve_worker_setup(cfg, cfg.database));
  if (cfg.executor.slurm()) slurm = std::make_unique<campaign::SlurmExecutor>(cfg.slurm_executor(), server.url());
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) {
    std::fprintf(stderr, "%sfurrow serve: stopping\n", journal_prefix(5));
    service.stopping();
    server.stop();
    logger.stop();
    io.stop();
  });
  run_until_stopped(io);
  if (worker) worker->stop();  // the running job goes back to the queue
}

}  // namespace

void register_serve(CLI::App& app) {
  auto* cmd = app.add_subcommand("serve", "Run the field-logging daemon with its HTTP API");
  auto a = std::make_shared<ServeArgs>();
  cmd->add_option("--config", a->config, "JSON config file (docs/config.md); flags override it, and a flag given twice counts as its last");
  cmd->add_option("--source", a->source, "serial:///dev/ttyUSB0?baud=115200, tcp://h:p, tcp-listen://127.0.0.1:p, udp://127.0.0.1:p, file://PATH?rate=realtime|max");
  cmd->add_option("--db", a->db, "SQLite database");
  cmd->add_option("--journal-dir", a->journal_dir, "Where raw journals go");
  cmd->add_option("--address", a->address, "HTTP address (default 127.0.0.1)");
  cmd->add_option("--port", a->port, "HTTP port (default 8080; 0 picks a free one)");
  cmd->add_option("--token", a->token, "Refused: a token on the command line shows in ps (use --token-file or $FURROW_TOKEN)");
  cmd->add_option("--token-file", a->token_file,
                  "File whose first line is the API's bearer token, required when not on loopback (else http.token_file, the credential furrow-api-token, $FURROW_TOKEN)");
  cmd->add_option("--layout", a->layout, "Frame layout JSON");
  cmd->add_option("--calibration", a->calibration, "Calibration JSON");
  cmd->add_option("--geometry", a->geometry, "Hitch geometry JSON");
  cmd->add_option("--soil-calibration", a->soil_calibration,
                  "auto (calibrate the soil once two depths have runs, then simulate with it) or off (the preset as printed)");
  cmd->add_flag("--no-worker", a->no_worker, "Do not run queued simulations here (run `furrow worker` instead)");
  cmd->add_flag("--integrity-check", a->integrity_check,
                "Check the database with PRAGMA integrity_check at start (slower) instead of quick_check");
  for (CLI::Option* o : cmd->get_options())
    if (o->get_name() != "--help") o->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  cmd->callback([a] { serve(serve_config_of(*a)); });
}

}  // namespace furrow::app
