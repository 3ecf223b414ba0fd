#include "furrow/jobs/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "furrow/common/error.hpp"
#include "furrow/common/utc_time.hpp"

namespace furrow::jobs {

namespace {
constexpr std::size_t kMaxValues = 1000;

double number(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) throw Error(what + ": '" + s + "' is not a number");
  return v;
}
std::string shortest(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
}  // namespace

std::vector<double> parse_grid_values(const std::string& text, const std::string& what) {
  std::vector<double> out;
  if (text.find(':') != std::string::npos) {
    const auto a = text.find(':'), b = text.find(':', a + 1);
    if (b == std::string::npos || text.find(':', b + 1) != std::string::npos)
      throw Error(what + ": '" + text + "': expected FROM:TO:STEP");
    const double from = number(text.substr(0, a), what), to = number(text.substr(a + 1, b - a - 1), what),
                 step = number(text.substr(b + 1), what);
    if (!(step > 0)) throw Error(what + ": the step must be > 0");
    if (to < from) throw Error(what + ": '" + text + "': TO is below FROM");
    if ((to - from) / step > double(kMaxValues)) throw Error(what + ": more than 1000 values");
    // Inclusive of TO when the steps land on it (to within rounding, never as much as half a step).
    const double slack = std::min(1e-9 * std::max(1.0, std::abs(to)), 0.5 * step);
    for (std::size_t k = 0;; ++k) {
      const double v = from + double(k) * step;
      if (v > to + slack) break;
      // A step below the values' resolution (150:150:1e-300) gives the same value for ever: the
      // count check above lets it through, as (to - from) / step is 0.
      if (!out.empty() && !(v > out.back()))
        throw Error(what + ": '" + text + "': the step " + text.substr(b + 1) + " is too small to change the value " +
                    shortest(out.back()));
      out.push_back(v);
      if (out.size() > kMaxValues) throw Error(what + ": more than 1000 values");
    }
  } else {
    std::size_t at = 0;
    while (at <= text.size()) {
      const auto comma = text.find(',', at);
      out.push_back(number(text.substr(at, comma == std::string::npos ? std::string::npos : comma - at), what));
      if (comma == std::string::npos) break;
      at = comma + 1;
    }
  }
  if (out.size() > kMaxValues) throw Error(what + ": more than 1000 values");
  return out;
}

SimParams SweepSpec::point(double depth_mm, double speed_mps) const {
  SimParams p;
  p.depth_setpoint_mm = depth_mm;
  p.speed_setpoint_mps = speed_mps;
  p.preset = preset;
  p.tool = tool;
  p.replicas = replicas;
  p.soil_model = soil_model;
  return p;
}

nlohmann::json SweepSpec::to_json() const {
  return {{"depths_mm", depths_mm}, {"speeds_mps", speeds_mps}, {"preset", preset},
          {"soil_model", soil_model}, {"tool", tool}, {"replicas", replicas}};
}

SweepSpec SweepSpec::from_json(const nlohmann::json& j) {
  SweepSpec s;
  auto values = [&](const char* key, double lo, double hi) {
    if (!j.contains(key) || !j[key].is_array() || j[key].empty()) throw Error(std::string("sweep: field '") + key + "': a list of numbers is needed");
    std::vector<double> v;
    for (const auto& x : j[key]) {
      if (!x.is_number() || !(x.get<double>() > lo && x.get<double>() <= hi))
        throw Error(std::string("sweep: field '") + key + "': every value must be in (" + std::to_string(int(lo)) + ", " +
                    std::to_string(int(hi)) + "]");
      v.push_back(x.get<double>());
    }
    if (v.size() > kMaxValues) throw Error(std::string("sweep: field '") + key + "': more than 1000 values");
    return v;
  };
  s.depths_mm = values("depths_mm", 0, 2000);
  s.speeds_mps = values("speeds_mps", 0, 20);
  if (s.depths_mm.size() * s.speeds_mps.size() > kMaxValues) throw Error("sweep: more than 1000 grid points");
  s.preset = j.value("preset", s.preset);
  s.soil_model = j.value("soil_model", "");
  s.tool = j.value("tool", "");
  s.replicas = j.value("replicas", 1);
  if (s.replicas < 1 || s.replicas > 16) throw Error("sweep: field 'replicas': must be in 1..16");
  return s;
}

nlohmann::json Sweep::to_json() const {
  return {{"id", id}, {"name", name}, {"created_at", created_at}, {"spec", spec.to_json()},
          {"points", spec.depths_mm.size() * spec.speeds_mps.size()}};
}

std::pair<Sweep, int> Sweeps::add(const SweepSpec& spec_in, const std::string& name) {
  const SweepSpec spec = SweepSpec::from_json(spec_in.to_json());  // the same checks as a stored one
  JobQueue q(db_);
  int added = 0;
  for (double d : spec.depths_mm)
    for (double v : spec.speeds_mps) added += q.enqueue(spec.point(d, v)).second ? 1 : 0;
  Sweep s;
  s.spec = spec;
  s.created_at = utc_now_iso8601();
  auto ins = db_.prepare("INSERT INTO sweeps (name, spec_json, created_at) VALUES (?1, ?2, ?3)");
  ins.bind(1, std::string_view(name)).bind(2, std::string_view(spec.to_json().dump())).bind(3, std::string_view(s.created_at)).run();
  s.id = db_.last_insert_rowid();
  s.name = name.empty() ? "sweep " + std::to_string(s.id) : name;
  if (name.empty()) {
    auto up = db_.prepare("UPDATE sweeps SET name = ?2 WHERE id = ?1");
    up.bind(1, s.id).bind(2, std::string_view(s.name)).run();
  }
  return {s, added};
}

std::optional<Sweep> Sweeps::get(std::int64_t id) {
  for (auto& s : list())
    if (s.id == id) return s;
  return std::nullopt;
}

std::vector<Sweep> Sweeps::list() {
  auto st = db_.prepare("SELECT id, name, spec_json, created_at FROM sweeps ORDER BY id");
  std::vector<Sweep> out;
  while (st.step()) {
    Sweep s;
    s.id = st.column_int(0);
    s.name = st.column_text(1);
    s.spec = SweepSpec::from_json(nlohmann::json::parse(st.column_text(2)));
    s.created_at = st.column_text(3);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace furrow::jobs
