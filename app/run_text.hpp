#pragma once
// The daemon's answers as a person reads them at the terminal (`furrow run status`, `run stop`):
// a few `label: value` lines, the values aligned, each number to a sensible precision with its
// unit. `--json` prints the answers themselves instead.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::app {

// Lines of `label: value`, the values starting in one column.
class LabelLines {
 public:
  void add(std::string label, std::string value) { lines_.emplace_back(std::move(label), std::move(value)); }
  std::string text() const;

 private:
  std::vector<std::pair<std::string, std::string>> lines_;
};

// `v` with `decimals` places, trailing zeros (and a bare point) dropped when `trim`:
// number_text(2.9499999999999997, 2) is "2.95", number_text(220.0, 1, true) "220".
std::string number_text(double v, int decimals, bool trim = false);

// GET /api/status: the link, what arrives, the stream's counters, the open run, journal, store.
std::string status_text(const nlohmann::json& status);
// A run as POST /api/runs/{id}/stop or GET /api/runs/{id} answer it: its summary.
std::string run_text(const nlohmann::json& run);

}  // namespace furrow::app
