#include "furrow/sim_result/pass_summary.hpp"

#include <type_traits>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"

namespace furrow::simlink {

namespace {

// Every key of one pass's summary with its member, in one list for the writer and the reader.
template <class Summary, class Visit>
void each_field(Summary& s, Visit&& visit) {
  visit("depth_mm", s.depth_mm);
  visit("speed_mps", s.speed_mps);
  visit("preset", s.preset);
  visit("duration_s", s.duration_s);
  visit("samples", s.samples);
  SteadyFigures::each(s, visit);
  visit("steady_sem_n", s.steady_sem_n);
  visit("mean_vertical_n", s.mean_vertical_n);
  visit("mean_lateral_n", s.mean_lateral_n);
  visit("bonds_total", s.bonds_total);
  visit("bonds_broken", s.bonds_broken);
  visit("bonds_broken_before_tool", s.bonds_broken_before_tool);
  visit("rest_force_ratio", s.rest_force_ratio);
  visit("resting_share", s.resting_share);
  visit("rest_events", s.rest_events);
  visit("wake_events", s.wake_events);
  visit("window_held_share", s.window_held_share);
  visit("window_activations", s.window_activations);
  visit("window_holds", s.window_holds);
  visit("ended_by", s.ended_by);
  visit("travel_done_m", s.travel_done_m);
  visit("engaged_travel_m", s.engaged_travel_m);
  visit("bed", s.bed);
  visit("wall_time_s", s.wall_time_s);
  visit("neighbour_rebuilds", s.neighbour_rebuilds);
  visit("resumed", s.resumed);
  visit("file", s.file);
}

// A value of the member's type at `key`, if the summary holds one.
template <class T>
void read_lenient(const nlohmann::json& j, const char* key, T& out) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  if constexpr (std::is_same_v<T, bool>) {
    if (it->is_boolean()) out = it->get<bool>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (it->is_string()) out = it->get<std::string>();
  } else if constexpr (std::is_same_v<T, nlohmann::json>) {
    out = *it;
  } else if constexpr (std::is_unsigned_v<T>) {
    if (it->is_number_unsigned()) out = it->get<T>();
  } else if constexpr (std::is_integral_v<T>) {
    if (it->is_number_integer()) out = it->get<T>();
  } else {
    if (it->is_number()) out = it->get<T>();
  }
}

// The key of the steady mean, as SteadyFigures spells it: what makes a summary a pass's.
const char* mean_key() {
  static const char* const key = [] {
    SteadyFigures f;
    const char* name = nullptr;
    SteadyFigures::each(f, [&](const char* k, auto& v) {
      if (static_cast<const void*>(&v) == static_cast<const void*>(&f.steady_mean_n)) name = k;
    });
    return name;
  }();
  return key;
}
bool has_mean(const nlohmann::json& j) { return j.is_object() && j.contains(mean_key()) && j[mean_key()].is_number(); }

constexpr const char* kReplicas = "replicas";
constexpr const char* kReplicaMean = "replica_mean_n";
constexpr const char* kReplicaSpread = "replica_spread_n";
constexpr const char* kReplicaLevelsOff = "replica_levels_off";
constexpr const char* kSoilModel = "soil_model";

}  // namespace

SteadyFigures SteadyFigures::of(const analysis::SteadyState& st, const std::vector<double>& time_s) {
  SteadyFigures f;
  f.steady_start_s = time_s[st.start_index];
  f.steady_mean_n = st.mean;
  f.steady_std_n = st.stddev;
  f.peak_to_peak_n = st.peak_to_peak();
  f.steady_trend_n = st.trend;
  f.steady_trend_share = st.trend_share;
  f.levels_off = st.levels_off();
  return f;
}

std::size_t SteadyFigures::engagement_record(const std::vector<double>& tool_x_m, double engaged_travel_m) {
  if (!(engaged_travel_m > 0) || tool_x_m.empty()) return 0;
  for (std::size_t k = 0; k < tool_x_m.size(); ++k)
    if (tool_x_m[k] - tool_x_m.front() >= engaged_travel_m) return k;
  return tool_x_m.size();
}

nlohmann::json PassSummary::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  each_field(*this, [&](const char* key, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<T, nlohmann::json>) {
      if (!v.is_null()) j[key] = v;
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!v.empty() || std::string(key) != "file") j[key] = v;
    } else {
      j[key] = v;
    }
  });
  return j;
}

PassSummary PassSummary::from_json(const nlohmann::json& j, const std::string& where) {
  if (!has_mean(j)) throw Error(where + ": not a pass's summary (no numeric " + mean_key() + ")");
  PassSummary s;
  each_field(s, [&](const char* key, auto& v) { read_lenient(j, key, v); });
  return s;
}

PassJobSummary PassJobSummary::of_replicas(std::vector<PassSummary> passes) {
  if (passes.empty()) throw Error("a pass job's summary needs at least one replica");
  PassJobSummary s;
  s.first = passes.front();
  if (passes.size() > 1) {
    std::vector<double> means;
    bool levels_off = true;
    for (const auto& p : passes) means.push_back(p.steady_mean_n), levels_off = levels_off && p.levels_off;
    const auto ms = analysis::mean_and_sd(means);
    s.replica_mean_n = ms.mean;
    s.replica_spread_n = ms.sd;
    s.replica_levels_off = levels_off;
    s.replicas = std::move(passes);
  }
  return s;
}

nlohmann::json PassJobSummary::to_json() const {
  nlohmann::json j = first.to_json();
  if (!replicas.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& r : replicas) list.push_back(r.to_json());
    j[kReplicas] = std::move(list);
  }
  if (replica_mean_n) j[kReplicaMean] = *replica_mean_n;
  if (replica_spread_n) j[kReplicaSpread] = *replica_spread_n;
  if (replica_levels_off) j[kReplicaLevelsOff] = *replica_levels_off;
  if (!soil_model.empty()) j[kSoilModel] = soil_model;
  return j;
}

PassJobSummary PassJobSummary::from_json(const nlohmann::json& j, const std::string& where) {
  PassJobSummary s;
  s.first = PassSummary::from_json(j, where);
  if (const auto it = j.find(kReplicas); it != j.end() && it->is_array()) {
    std::size_t k = 0;
    for (const auto& r : *it) {
      ++k;
      // A replica without a mean is left out, as the report always did.
      if (has_mean(r))
        s.replicas.push_back(PassSummary::from_json(r, where + ": replica " + std::to_string(k)));
    }
  }
  auto number = [&](const char* key) -> std::optional<double> {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? std::optional<double>(it->get<double>()) : std::nullopt;
  };
  s.replica_mean_n = number(kReplicaMean);
  s.replica_spread_n = number(kReplicaSpread);
  if (const auto it = j.find(kReplicaLevelsOff); it != j.end() && it->is_boolean()) s.replica_levels_off = it->get<bool>();
  read_lenient(j, kSoilModel, s.soil_model);
  return s;
}

std::optional<PassJobSummary> PassJobSummary::try_from_json(const nlohmann::json& j) {
  if (!has_mean(j)) return std::nullopt;
  return from_json(j, "job summary");
}

}  // namespace furrow::simlink
