#include "furrow/sim_result/result_check.hpp"

#include <cmath>
#include <type_traits>
#include <utility>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::simlink {
namespace {

// Series a pass result holds, and which may be absent (results older than the wall forces).
struct SeriesName {
  const char* name;
  bool required;
};
constexpr SeriesName kSeries[] = {{"time_s", true},     {"tool_x_m", true},     {"draft_n", true},
                                  {"vertical_n", true}, {"lateral_n", true},    {"bonds_broken", true},
                                  {"far_wall_n", false}, {"bin_drag_n", false}};

[[noreturn]] void invalid(const std::filesystem::path& file, const std::string& what) {
  throw InvalidResult(file.string() + ": not a valid pass result: " + what);
}

double finite_attr(const h5::Group& root, const std::filesystem::path& file, const char* name) {
  if (!root.has_attr(name)) invalid(file, "attribute '" + std::string(name) + "' is missing");
  double v = 0;
  try {
    v = root.attr_double(name);
  } catch (const Error& e) {
    invalid(file, "attribute '" + std::string(name) + "': " + e.what());
  }
  if (!std::isfinite(v)) invalid(file, "attribute '" + std::string(name) + "' is not finite");
  return v;
}

nlohmann::json json_attr(const h5::Group& root, const std::filesystem::path& file, const char* name) {
  if (!root.has_attr(name)) invalid(file, "attribute '" + std::string(name) + "' is missing");
  try {
    auto j = parse_json_text(root.attr_string(name), file.string() + "@" + name);
    if (!j.is_object()) invalid(file, "attribute '" + std::string(name) + "' is not a JSON object");
    return j;
  } catch (const InvalidResult&) {
    throw;
  } catch (const Error& e) {
    invalid(file, e.what());
  }
}

double positive(const nlohmann::json& j, const std::filesystem::path& file, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) invalid(file, "preset_json has no number '" + std::string(key) + "'");
  const double v = j[key].get<double>();
  if (!(std::isfinite(v) && v > 0)) invalid(file, "preset_json's '" + std::string(key) + "' is not a positive number");
  return v;
}

// The declared length of each series present, all equal and at most `max_records`.
std::size_t series_length(const h5::Group& draft, const std::filesystem::path& file, std::size_t max_records) {
  std::optional<std::size_t> n;
  for (const auto& s : kSeries) {
    if (!draft.exists(s.name)) {
      if (s.required) invalid(file, "series 'draft/" + std::string(s.name) + "' is missing");
      continue;
    }
    const auto dims = draft.dims(s.name);
    if (dims.size() != 1) invalid(file, "series 'draft/" + std::string(s.name) + "' is not one-dimensional");
    if (!s.required && dims[0] == 0) continue;  // written empty when the pass had no such force
    if (dims[0] > max_records)
      invalid(file, "series 'draft/" + std::string(s.name) + "' has " + std::to_string(dims[0]) +
                        " records; the pass it describes records at most " + std::to_string(max_records));
    if (n && *n != dims[0])
      invalid(file, "series 'draft/" + std::string(s.name) + "' has " + std::to_string(dims[0]) + " records, 'draft/time_s' " +
                        std::to_string(*n));
    n = dims[0];
  }
  return *n;
}

void check_finite(const std::vector<double>& v, const std::filesystem::path& file, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) invalid(file, "series 'draft/" + std::string(name) + "' is not finite at record " + std::to_string(i));
}

// `stated` must be what the curve gives: equal but for the last bits of the arithmetic.
void same(double stated, double recomputed, const std::filesystem::path& file, const char* name) {
  if (std::abs(stated - recomputed) <= 1e-9 * std::max(1.0, std::abs(recomputed))) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "attribute '%s' is %.9g, but the file's own curve gives %.9g", name, stated, recomputed);
  invalid(file, buf);
}

void check_curve(const PassResult& r, const std::filesystem::path& file) {
  const auto& t = r.time_s;
  check_finite(t, file, "time_s");
  check_finite(r.tool_x_m, file, "tool_x_m");
  check_finite(r.draft_n, file, "draft_n");
  check_finite(r.vertical_n, file, "vertical_n");
  check_finite(r.lateral_n, file, "lateral_n");
  check_finite(r.far_wall_n, file, "far_wall_n");
  check_finite(r.bin_drag_n, file, "bin_drag_n");
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1])) invalid(file, "series 'draft/time_s' does not rise at record " + std::to_string(i));
  if (t.size() < 10) invalid(file, "the curve has " + std::to_string(t.size()) + " records; a pass has at least 10");
  // The steady figures again, from the curve, by the pass's own rule (summarise in the study):
  // MSER-5 over the whole curve, or from the tool's engagement when its preset says so.
  std::size_t first = 0;
  try {
    first = SteadyFigures::engagement_record(r.tool_x_m, r.steady_from_travel_m("its preset_json"));
  } catch (const Error& e) {
    invalid(file, e.what());
  }
  SteadyFigures again = SteadyFigures::of(analysis::mser5_from(r.draft_n, first), t);
  std::vector<std::pair<const char*, double>> recomputed;
  SteadyFigures::each(again, [&](const char* key, const auto& v) { recomputed.emplace_back(key, double(v)); });
  std::size_t k = 0;
  SteadyFigures::each(r, [&](const char* key, const auto& v) {
    const double want = recomputed[k++].second;
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>) {
      if (double(v) != want) invalid(file, "attribute '" + std::string(key) + "' is not what the file's own curve gives");
    } else {
      same(v, want, file, key);
    }
  });
}

// The file opened to read, which is where the HDF5 layer's structure and size rules are checked:
// their refusal is this file's InvalidResult.
h5::File open_checked(const std::filesystem::path& file) {
  try {
    return h5::File(file, h5::File::Mode::read_only);
  } catch (const Error& e) {
    throw InvalidResult(std::string(e.what()));
  }
}

}  // namespace

std::size_t max_pass_records(double travel_m, double speed_mps, double record_interval_s) {
  const double records = travel_m / speed_mps / record_interval_s;
  if (!std::isfinite(records) || records < 0 || records > 1e8) return 0;
  // A record every whole number of steps: the interval rounds, by up to half a step, so allow
  // a tenth more, and the first record at t = 0 with a few for the last partial interval.
  return std::size_t(std::ceil(records * 1.1)) + 10;
}

PassResult check_pass_result(const std::filesystem::path& file, const PassExpectation& expect) {
  const h5::File f = open_checked(file);
  const auto root = f.root();
  if (finite_attr(root, file, "format") != double(kPassResultFormat))
    invalid(file, "attribute 'format' is not " + std::to_string(kPassResultFormat));
  const double depth = finite_attr(root, file, "depth_mm"), speed = finite_attr(root, file, "speed_mps");
  if (!(depth > 0 && depth < 2000)) invalid(file, "attribute 'depth_mm' is not a depth in mm");
  if (!(speed > 0 && speed < 50)) invalid(file, "attribute 'speed_mps' is not a speed in m/s");
  if (expect.depth_mm && std::abs(depth - *expect.depth_mm) > 1e-9)
    invalid(file, "it is a pass at " + std::to_string(depth) + " mm, the job's is at " + std::to_string(*expect.depth_mm) + " mm");
  if (expect.speed_mps && std::abs(speed - *expect.speed_mps) > 1e-9)
    invalid(file, "it is a pass at " + std::to_string(speed) + " m/s, the job's is at " + std::to_string(*expect.speed_mps) + " m/s");
  SteadyFigures names;
  SteadyFigures::each(names, [&](const char* key, const auto& v) {
    const double x = finite_attr(root, file, key);
    if (std::is_same_v<std::decay_t<decltype(v)>, bool> && x != 0 && x != 1)
      invalid(file, "attribute '" + std::string(key) + "' is not 0 or 1");
  });
  if (!(finite_attr(root, file, "time_step_s") > 0)) invalid(file, "attribute 'time_step_s' is not positive");
  const auto preset = json_attr(root, file, "preset_json");
  const auto summary = json_attr(root, file, "summary_json");
  const std::size_t max_records =
      max_pass_records(positive(preset, file, "travel_m"), speed, positive(preset, file, "record_interval_s"));
  if (!root.exists("draft")) invalid(file, "group 'draft' is missing");
  series_length(root.open_group("draft"), file, max_records);
  if (root.exists("tool")) {
    const auto dims = root.open_group("tool").dims("triangles_m");
    if (dims.size() != 3 || dims[1] != 3 || dims[2] != 3 || dims[0] > 2000000)
      invalid(file, "dataset 'tool/triangles_m' is not n x 3 x 3 with at most 2e6 triangles");
  }
  PassResult r;
  try {
    r = PassResult::read(file);
  } catch (const Error& e) {
    invalid(file, e.what());
  }
  check_curve(r, file);
  PassSummary stated;
  try {
    stated = PassSummary::from_json(summary, "summary_json");
  } catch (const Error& e) {
    invalid(file, e.what());
  }
  if (stated.steady_mean_n != r.steady_mean_n) invalid(file, "summary_json's steady_mean_n is not the file's");
  for (double v : r.tool_triangles_m)
    if (!std::isfinite(v)) invalid(file, "dataset 'tool/triangles_m' is not finite");
  return r;
}

void check_pass_checkpoint(const std::filesystem::path& file) {
  const h5::File f = open_checked(file);
  const auto root = f.root();
  auto bad = [&](const std::string& what) { throw InvalidResult(file.string() + ": not a valid pass checkpoint: " + what); };
  try {
    if (!root.has_attr("request") || root.attr_string("request").empty()) bad("attribute 'request' is missing");
    if (!root.exists("world") || !root.open_group("world").has_attr("checkpoint_version")) bad("group 'world' is missing");
    if (!root.exists("draft")) bad("group 'draft' is missing");
    const auto draft = root.open_group("draft");
    // The draft so far: the same series as a result's, of equal lengths (the budget bounds them).
    std::optional<hsize_t> n;
    for (const auto& s : kSeries) {
      if (!draft.exists(s.name)) {
        if (s.required) bad("series 'draft/" + std::string(s.name) + "' is missing");
        continue;
      }
      const auto dims = draft.dims(s.name);
      if (dims.size() == 1 && !s.required && dims[0] == 0) continue;  // written empty
      if (dims.size() != 1 || (n && *n != dims[0])) bad("series 'draft/" + std::string(s.name) + "' differs in shape");
      n = dims[0];
    }
  } catch (const InvalidResult&) {
    throw;
  } catch (const Error& e) {
    bad(e.what());
  }
}

}  // namespace furrow::simlink
