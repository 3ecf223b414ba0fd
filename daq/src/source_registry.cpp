// The scheme table, URI parsing and the status as JSON. A new source: one file with its
// make_*_source() and one line in kSchemes.
#include <cctype>
#include <ctime>

#include "furrow/common/error.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/daq/source.hpp"
#include "link_base.hpp"

namespace furrow::daq {

const char* link_state_name(LinkState s) {
  switch (s) {
    case LinkState::connecting: return "connecting";
    case LinkState::up: return "up";
    case LinkState::down: return "down";
    case LinkState::finished: return "finished";
  }
  return "unknown";
}

namespace {


int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string percent_decode(const std::string& uri, const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    const int hi = i + 2 < s.size() ? hex_value(s[i + 1]) : -1, lo = hi >= 0 ? hex_value(s[i + 2]) : -1;
    if (hi < 0 || lo < 0) throw Error("source URI '" + uri + "': bad percent escape '" + s.substr(i, 3) + "'");
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return out;
}

using Factory = std::unique_ptr<Source> (*)(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);
struct Scheme {
  const char* name;
  Factory make;
};
constexpr Scheme kSchemes[] = {
    {"serial", detail::make_serial_source},
    {"tcp", detail::make_tcp_source},
    {"tcp-listen", detail::make_tcp_listen_source},
    {"udp", detail::make_udp_source},
    {"file", detail::make_file_source},
};

}  // namespace

nlohmann::json SourceStatus::to_json() const {
  return {{"uri", uri},
          {"state", link_state_name(state)},
          {"last_error", last_error},
          {"last_error_at", last_error.empty() ? nlohmann::json(nullptr)
                                               : nlohmann::json(utc_iso8601(last_error_at, TimeFormat::millis))},
          {"bytes", bytes},
          {"chunks", chunks},
          {"reconnects", reconnects},
          {"attempts", attempts},
          {"state_since", utc_iso8601(state_since, TimeFormat::millis)},
          {"state_since_unix_us",
           std::chrono::duration_cast<std::chrono::microseconds>(state_since.time_since_epoch()).count()},
          {"local", local},
          {"peer", peer}};
}

SourceUri SourceUri::parse(const std::string& text) {
  SourceUri u;
  u.text = text;
  const std::string examples =
      " (expected e.g. serial:///dev/ttyUSB0?baud=115200, tcp://host:port, tcp-listen://127.0.0.1:port, "
      "udp://127.0.0.1:port, file://PATH?rate=realtime)";
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0) throw Error("source URI '" + text + "': no scheme" + examples);
  u.scheme = text.substr(0, colon);
  for (std::size_t i = 0; i < u.scheme.size(); ++i) {
    const char c = u.scheme[i];
    const bool ok = std::islower(static_cast<unsigned char>(c)) ||
                    (i > 0 && (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.'));
    if (!ok) throw Error("source URI '" + text + "': bad scheme '" + u.scheme + "'" + examples);
  }
  std::string rest = text.substr(colon + 1);
  if (rest.rfind("//", 0) == 0) rest.erase(0, 2);
  const auto q = rest.find('?');
  u.target = percent_decode(text, rest.substr(0, q));
  if (u.target.empty()) throw Error("source URI '" + text + "': nothing after the scheme" + examples);
  if (q != std::string::npos) {
    const std::string query = rest.substr(q + 1);
    std::size_t pos = 0;
    while (pos <= query.size()) {
      const auto amp = std::min(query.find('&', pos), query.size());
      const std::string item = query.substr(pos, amp - pos);
      pos = amp + 1;
      if (item.empty()) continue;
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        throw Error("source URI '" + text + "': parameter '" + item + "' is not key=value");
      const std::string key = percent_decode(text, item.substr(0, eq));
      if (!u.query.emplace(key, percent_decode(text, item.substr(eq + 1))).second)
        throw Error("source URI '" + text + "': parameter '" + key + "' given twice");
    }
  }
  return u;
}

std::unique_ptr<Source> make_source(boost::asio::io_context& io, const std::string& uri, ReconnectPolicy policy) {
  const SourceUri u = SourceUri::parse(uri);
  for (const auto& s : kSchemes)
    if (u.scheme == s.name) return s.make(io, u, policy);
  std::string known;
  for (const auto& s : kSchemes) known += (known.empty() ? "" : ", ") + std::string(s.name);
  throw Error("source URI '" + uri + "': unknown scheme '" + u.scheme + "' (known: " + known + ")");
}

}  // namespace furrow::daq
