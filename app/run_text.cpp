#include "run_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "furrow/common/utc_time.hpp"

namespace furrow::app {

std::string LabelLines::text() const {
  std::size_t width = 0;
  for (const auto& [label, value] : lines_) width = std::max(width, label.size());
  std::string s;
  for (const auto& [label, value] : lines_) s += label + ":" + std::string(width - label.size() + 2, ' ') + value + "\n";
  return s;
}

std::string number_text(double v, int decimals, bool trim) {
  if (!std::isfinite(v)) return std::isnan(v) ? "n/a" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (trim && s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

namespace {

std::optional<double> number_at(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nullopt;
  return j[key].get<double>();
}

std::string text_at(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

long long count_at(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<long long>() : 0;
}

// `v` with its unit, or "n/a".
std::string with_unit(const std::optional<double>& v, int decimals, const char* unit) {
  return v ? number_text(*v, decimals) + " " + unit : std::string("n/a");
}

// The decode counters that say something went wrong on the link.
std::string fault_counts(const nlohmann::json& c) {
  return std::to_string(count_at(c, "frames_lost")) + " lost, " + std::to_string(count_at(c, "crc_failures")) +
         " CRC failures, " + std::to_string(count_at(c, "duplicates")) + " duplicates, " +
         std::to_string(count_at(c, "restarts")) + " collector restarts";
}

std::string when(const std::string& iso_utc) { return iso_utc.empty() ? "-" : local_time_text(iso_utc); }

void add_link(LabelLines& l, const nlohmann::json& link) {
  const std::string state = text_at(link, "state"), error = text_at(link, "last_error");
  std::string v = state.empty() ? "unknown" : state;
  if (const auto uri = text_at(link, "uri"); !uri.empty()) v += ", " + uri;
  if (const auto since = text_at(link, "state_since"); !since.empty()) v += ", since " + when(since);
  l.add("link", v);
  // An error is the state's reason while the link is not up; once it is up, it is history.
  if (!error.empty()) l.add(state == "up" ? "earlier error" : "error", error);
}

void add_open_run(LabelLines& l, const nlohmann::json& run) {
  if (!run.is_object()) {
    l.add("open run", "none");
    return;
  }
  l.add("open run", std::to_string(count_at(run, "id")) + ": " + std::to_string(count_at(run, "samples")) + " samples (" +
                        std::to_string(count_at(run, "committed")) + " committed), " +
                        (run.value("tare_done", false) ? "tare done" : "taring"));
  l.add("run frames", fault_counts(run.value("counters", nlohmann::json::object())));
}

void add_store_parts(LabelLines& l, const nlohmann::json& st) {
  const auto& journal = st.value("journal", nlohmann::json::object());
  if (journal.is_object()) {
    std::string v = text_at(journal, "path").empty() ? "none" : text_at(journal, "path");
    if (const auto b = number_at(journal, "bytes")) v += ", " + (*b < 1e6 ? number_text(*b / 1e3, 1) + " kB" : number_text(*b / 1e6, 1) + " MB");
    if (const auto e = text_at(journal, "error"); !e.empty()) v += "; failing since " + when(text_at(journal, "failing_since")) + ": " + e;
    l.add("journal", v);
  }
  const auto& store = st.value("store", nlohmann::json::object());
  if (store.is_object()) {
    std::string v = text_at(store, "path");
    if (const auto e = text_at(store, "error"); !e.empty()) v += "; error: " + e;
    l.add("store", v);
  }
  const auto& outputs = st.value("outputs", nlohmann::json::object());
  for (const auto& [name, o] : outputs.items()) {
    std::string v = o.value("connected", false) ? "connected" : "not connected";
    v += ", " + std::to_string(count_at(o, "queued")) + " queued, " + std::to_string(count_at(o, "dropped")) + " dropped";
    if (const auto e = text_at(o, "last_error"); !e.empty()) v += "; " + e;
    l.add("output " + name, v);
  }
  for (const auto& r : st.value("recovered", nlohmann::json::array()))
    if (r.is_string()) l.add("recovered", r.get<std::string>());
}

}  // namespace

std::string status_text(const nlohmann::json& st) {
  LabelLines l;
  add_link(l, st.value("link", nlohmann::json::object()));
  std::string rate = with_unit(number_at(st, "frames_per_s"), 1, "frames/s") + ", " + with_unit(number_at(st, "bytes_per_s"), 0, "B/s");
  if (const auto silent = number_at(st, "silent_for_s")) rate += ", last byte " + number_text(*silent, 2) + " s ago";
  else rate += ", nothing received yet";
  l.add("receiving", rate);
  const auto& c = st.value("counters", nlohmann::json::object());
  l.add("frames", std::to_string(count_at(c, "good_frames")) + " good, " + fault_counts(c) + " (since the daemon started)");
  add_open_run(l, st.value("open_run", nlohmann::json()));
  add_store_parts(l, st);
  return l.text();
}

std::string run_text(const nlohmann::json& run) {
  LabelLines l;
  std::string head = std::to_string(count_at(run, "id"));
  if (const auto name = text_at(run, "name"); !name.empty()) head += " \"" + name + "\"";
  l.add("run", head + ", " + text_at(run, "state"));
  const std::string started = text_at(run, "started_at");
  // The UTC time beside the local one, unless they are the same (TZ is UTC).
  const std::string local = when(started), utc = utc_time_text(started);
  l.add("started", local + (started.empty() || local == utc ? "" : " (" + utc + ")"));
  if (const auto ended = text_at(run, "ended_at"); !ended.empty()) l.add("ended", when(ended));
  const auto depth = number_at(run, "depth_setpoint_mm");
  l.add("set-points", (depth ? number_text(*depth, 1, true) + " mm" : std::string("n/a")) + ", " +
                          with_unit(number_at(run, "speed_setpoint_mps"), 2, "m/s") + ", repeat " +
                          std::to_string(count_at(run, "repeat")));
  l.add("samples", std::to_string(count_at(run, "sample_count")) + " over " + with_unit(number_at(run, "duration_s"), 2, "s"));
  if (const auto tare = number_at(run, "tare_window_s")) l.add("tare window", number_text(*tare, 2) + " s");
  const auto mean = number_at(run, "mean_draft_n");
  if (mean) {
    const bool by_hand = run.value("steady_manual", false);
    l.add("mean draft", number_text(*mean, 1) + " N over the steady window " + with_unit(number_at(run, "steady_start_s"), 2, "s") +
                            " to " + with_unit(number_at(run, "steady_end_s"), 2, "s") + (by_hand ? " (set by hand)" : " (MSER-5)"));
    l.add("draft sd", with_unit(number_at(run, "draft_stddev_n"), 1, "N"));
    l.add("peak-to-peak", with_unit(number_at(run, "draft_peak_to_peak_n"), 1, "N"));
  } else {
    l.add("mean draft", "n/a (no steady window)");
  }
  l.add("frames", fault_counts(run.value("counters", nlohmann::json::object())));
  const auto gaps = run.value("gaps", nlohmann::json::array());
  if (!gaps.empty()) {
    double total = 0;
    long long lost = 0;
    for (const auto& g : gaps) total += number_at(g, "duration_s").value_or(0), lost += count_at(g, "frames_lost");
    l.add("link gaps", std::to_string(gaps.size()) + ", " + number_text(total, 2) + " s in all, " + std::to_string(lost) + " frames lost");
  }
  const auto losses = run.value("journal_losses", nlohmann::json::array());
  if (!losses.empty())
    l.add("journal losses", std::to_string(losses.size()) + " (the journal cannot rebuild this run whole: docs/journal.md)");
  return l.text();
}

}  // namespace furrow::app
