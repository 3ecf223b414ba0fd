#pragma once
// A blocking HTTP/1.1 client for the command line (`furrow run`, `furrow tail`) and tests.
#include <chrono>
#include <functional>
#include <map>
#include <utility>
#include <vector>
#include <optional>
#include <string>

namespace furrow::web {

struct ClientResponse {
  int status = 0;
  std::string content_type;
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names (the last of a repeated one)
};

struct Endpoint {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;
  std::optional<std::string> token;
  // "http://127.0.0.1:8080" or "127.0.0.1:8080"; throws furrow::Error on anything else.
  static Endpoint parse(const std::string& url);
};

// Throws furrow::Error naming the address when it cannot connect.
ClientResponse http_request(const Endpoint& ep, const std::string& method, const std::string& target,
                            const std::string& body = "", std::chrono::seconds timeout = std::chrono::seconds(10),
                            const std::string& content_type = "application/json",
                            const std::vector<std::pair<std::string, std::string>>& extra_headers = {});

// Reads a Server-Sent Events stream, calling on_event(event, data) for each event until it
// returns false, the server closes, or `max_duration` passes.
void read_event_stream(const Endpoint& ep, const std::string& target,
                       const std::function<bool(const std::string& event, const std::string& data)>& on_event,
                       std::chrono::milliseconds max_duration = std::chrono::hours(24 * 365));

}  // namespace furrow::web
