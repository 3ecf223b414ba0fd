#include "furrow/web/http_config.hpp"

#include <arpa/inet.h>

#include "furrow/common/secret.hpp"
#include "furrow/common/text.hpp"

namespace furrow::web {

bool is_loopback_address(const std::string& a) {
  return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

bool is_ip_address(const std::string& a) {
  unsigned char buf[sizeof(in6_addr)];
  return a == "localhost" || ::inet_pton(AF_INET, a.c_str(), buf) == 1 || ::inet_pton(AF_INET6, a.c_str(), buf) == 1;
}

HttpServerConfig HttpServerConfig::from_config(const JsonObject& daemon) {
  HttpServerConfig c;
  const auto h = daemon.optional_object("http");
  if (!h) return c;
  h->only({"address", "port", "token", "token_file", "max_connections", "max_event_streams"});
  c.address = h->string_or("address", c.address);
  c.port = static_cast<int>(h->integer_in("port", c.port, 0, 65535));
  if (h->has("token") && h->has("token_file")) throw Error(daemon.where() + ": field 'http': give token or token_file, not both");
  if (h->has("token")) c.token = h->string("token");
  if (h->has("token_file")) c.token = read_secret(h->string("token_file"), nullptr, "the API token (http.token_file)");
  c.max_connections = static_cast<int>(h->integer_in("max_connections", 0, 0, 100000));
  c.max_event_streams = static_cast<int>(h->integer_in("max_event_streams", 0, 0, 100000));
  return c;
}

void HttpServerConfig::validate(const std::string& where) const {
  auto bad = [&](const char* key, const std::string& what) { throw Error(where + ": field '" + key + "': " + what); };
  if (port < 0 || port > 65535) bad("http.port", "must be 0..65535");
  if (!is_ip_address(address))
    bad("http.address", "'" + to_valid_utf8(address.substr(0, 80)) + "' is not an IP address (say 127.0.0.1, ::1 or 0.0.0.0) or localhost");
  if (max_event_streams > 0 && max_connections > 0 && max_event_streams >= max_connections)
    bad("http.max_event_streams", "must be below http.max_connections, so that the API stays reachable");
  if (!is_loopback_address(address) && (!token || token->size() < 16))
    bad("http.token", "binding to " + address + " (not loopback) needs a token of at least 16 characters, checked on every request");
}

nlohmann::json HttpServerConfig::to_json() const {
  nlohmann::json http = {{"address", address}, {"port", port}};
  if (token) http["token"] = "(set)";
  http["max_connections"] = max_connections;
  http["max_event_streams"] = max_event_streams;
  return http;
}

ServerLimits HttpServerConfig::limits() const {
  ServerLimits l;
  l.max_connections = std::size_t(max_connections);
  l.max_event_streams = std::size_t(max_event_streams);
  return l;
}

}  // namespace furrow::web
