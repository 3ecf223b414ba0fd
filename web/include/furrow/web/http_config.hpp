#pragma once
// The HTTP server's settings, the daemon's "http" section (docs/config.md): where it listens,
// its token and how many connections it holds.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/web/http_server.hpp"

namespace furrow::web {

struct HttpServerConfig {
  std::string address = "127.0.0.1";
  int port = 8080;
  std::optional<std::string> token;  // required when the address is not loopback
  // Connections the server holds at once, and of them event streams (/api/live); 0: from the
  // process's file limit (RLIMIT_NOFILE), leaving room for the database, journal and worker.
  int max_connections = 0;
  int max_event_streams = 0;

  // The "http" section of `daemon` (the config file's object), if it has one: token or
  // token_file (read now; a missing or empty file is an error naming it), never both.
  static HttpServerConfig from_config(const JsonObject& daemon);
  // Throws furrow::Error naming `where` and the field ("http.port") unless the settings hold
  // together: an address that can be bound, and a token of 16+ characters off loopback.
  void validate(const std::string& where) const;
  nlohmann::json to_json() const;  // the token as "(set)"
  ServerLimits limits() const;
};

bool is_loopback_address(const std::string& address);
// An address the HTTP server can bind: IPv4 or IPv6 text, or "localhost".
bool is_ip_address(const std::string& address);

}  // namespace furrow::web
