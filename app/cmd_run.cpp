// furrow run start|stop|status, furrow tail: the operator's terminal, talking to the daemon.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "run_text.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/web/http_client.hpp"

namespace furrow::app {
namespace {

// `token` is what --token was given: refused, as every secret on a command line is; the token
// comes from --token-file or $FURROW_TOKEN.
web::Endpoint endpoint(const std::string& url, const std::string& token, const std::string& token_file) {
  if (!token.empty())
    throw Error("--token: a token on the command line shows in ps to every user of the machine; use --token-file FILE "
                "or $FURROW_TOKEN");
  auto ep = web::Endpoint::parse(url);
  ep.token = read_secret(token_file, "FURROW_TOKEN", "the daemon's API token (--token-file)");
  return ep;
}

nlohmann::json call(const web::Endpoint& ep, const std::string& method, const std::string& target,
                    const std::string& body = "") {
  const auto r = web::http_request(ep, method, target, body);
  nlohmann::json j = nlohmann::json::parse(r.body, nullptr, false);
  if (r.status >= 400) {
    const std::string msg = j.is_object() && j.contains("error") ? j["error"].get<std::string>() : r.body;
    throw Error(method + " " + target + ": " + std::to_string(r.status) + ": " + msg);
  }
  return j;
}

}  // namespace

void register_run(CLI::App& app) {
  auto* run = app.add_subcommand("run", "Start, stop or look at runs on the daemon");
  run->require_subcommand(1);
  auto url = std::make_shared<std::string>("http://127.0.0.1:8080");
  auto token = std::make_shared<std::string>(), token_file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  // Before the action or after it: `run --url U start ...` and `run start --url U ...` (the
  // actions pass the options they do not know to `run`: fallthrough).
  run->add_option("--url", *url, "The daemon")->capture_default_str();
  run->add_option("--token", *token, "Refused: use --token-file or $FURROW_TOKEN");
  run->add_option("--token-file", *token_file, "File whose first line is the daemon's API token (else $FURROW_TOKEN)");
  run->add_flag("--json", *json, "Print the daemon's JSON answer (for scripts) instead of text");

  auto* start = run->add_subcommand("start", "Start a run; prints its id");
  struct StartArgs {
    double depth = 0, speed = 0, tare = -1, moisture = -1, porosity = -1;
    int repeat = 1;
    std::string notes, name, texture;
  };
  auto s = std::make_shared<StartArgs>();
  start->add_option("--depth-mm", s->depth, "Depth set-point")->required();
  start->add_option("--speed-mps", s->speed, "Speed set-point")->required();
  start->add_option("--repeat", s->repeat, "Repeat number")->capture_default_str();
  start->add_option("--tare-s", s->tare, "Tare window at the start (implement lifted)");
  start->add_option("--name", s->name, "Run name");
  start->add_option("--notes", s->notes, "Notes");
  start->add_option("--moisture-pct", s->moisture, "Soil moisture");
  start->add_option("--porosity", s->porosity, "Soil porosity");
  start->add_option("--texture", s->texture, "Soil texture");
  start->callback([=] {
    nlohmann::json body = {{"depth_setpoint_mm", s->depth}, {"speed_setpoint_mps", s->speed}, {"repeat", s->repeat}};
    if (s->tare > 0) body["tare_window_s"] = s->tare;
    if (!s->name.empty()) body["name"] = s->name;
    if (!s->notes.empty()) body["notes"] = s->notes;
    if (s->moisture >= 0) body["moisture_pct"] = s->moisture;
    if (s->porosity >= 0) body["porosity"] = s->porosity;
    if (!s->texture.empty()) body["texture"] = s->texture;
    const auto r = call(endpoint(*url, *token, *token_file), "POST", "/api/runs", body.dump());
    if (*json) std::printf("%s\n", r.dump(2).c_str());
    else std::printf("%lld\n", r["id"].get<long long>());
  });

  auto* stop = run->add_subcommand("stop", "Stop the open run (or RUN); prints its summary");
  auto id = std::make_shared<long long>(0);
  stop->add_option("RUN", *id, "Run id (default: the open run)");
  stop->callback([=] {
    const auto ep = endpoint(*url, *token, *token_file);
    long long run_id = *id;
    if (run_id == 0) {
      const auto st = call(ep, "GET", "/api/status");
      if (st["open_run"].is_null()) throw Error("no run is open");
      run_id = st["open_run"]["id"].get<long long>();
    }
    const auto r = call(ep, "POST", "/api/runs/" + std::to_string(run_id) + "/stop");
    std::printf("%s", *json ? (r.dump(2) + "\n").c_str() : run_text(r).c_str());
  });

  auto* status = run->add_subcommand("status", "The daemon's status: link, rates, counters, open run");
  status->callback([=] {
    const auto r = call(endpoint(*url, *token, *token_file), "GET", "/api/status");
    std::printf("%s", *json ? (r.dump(2) + "\n").c_str() : status_text(r).c_str());
  });
  for (auto* action : {start, stop, status}) action->fallthrough();
}

void register_tail(CLI::App& app) {
  auto* cmd = app.add_subcommand("tail", "Print the live draft from the daemon");
  auto url = std::make_shared<std::string>("http://127.0.0.1:8080");
  auto token = std::make_shared<std::string>(), token_file = std::make_shared<std::string>();
  auto count = std::make_shared<long long>(0);
  auto duration = std::make_shared<double>(0);
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--url", *url, "The daemon")->capture_default_str();
  cmd->add_option("--token", *token, "Refused: use --token-file or $FURROW_TOKEN");
  cmd->add_option("--token-file", *token_file, "File whose first line is the daemon's API token (else $FURROW_TOKEN)");
  cmd->add_option("--count,-n", *count, "Stop after this many samples");
  cmd->add_option("--duration-s", *duration, "Stop after this long");
  cmd->add_flag("--json", *json, "Print each event's JSON");
  cmd->callback([=] {
    long long n = 0;
    const auto limit = *duration > 0 ? std::chrono::milliseconds(static_cast<long long>(*duration * 1000))
                                     : std::chrono::milliseconds(std::chrono::hours(24 * 365));
    if (!*json) std::printf("%8s %10s %10s %8s\n", "t_s", "draft_N", "vertical_N", "run");
    web::read_event_stream(
        endpoint(*url, *token, *token_file), "/api/live",
        [&](const std::string&, const std::string& data) {
          if (*json) {
            std::printf("%s\n", data.c_str());
          } else {
            const auto j = nlohmann::json::parse(data, nullptr, false);
            if (j.is_discarded()) return true;
            std::printf("%8.2f %10.1f %10.1f %8s\n", j["t_s"].get<double>(), j["draft_n"].get<double>(),
                        j["vertical_n"].get<double>(), j["run_id"].is_null() ? "-" : j["run_id"].dump().c_str());
          }
          std::fflush(stdout);
          return !(*count > 0 && ++n >= *count);
        },
        limit);
  });
}

}  // namespace furrow::app
