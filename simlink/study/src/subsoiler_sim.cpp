// One pass of the subsoiler through a bonded bed: presets, the run with its recorded draft
// curve, checkpoints for resuming, the steady-state summary (docs/subsoiler.md).
#include <chrono>
#include <cmath>
#include <fstream>
#include <omp.h>
#include <optional>
#include <unistd.h>

#include "furrow/common/budget.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/common/progress.hpp"
#include "furrow/analysis/steady_state.hpp"
#include "furrow/sim_result/result_check.hpp"
#include "furrow/dem/scene.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/dem/snapshots.hpp"

#ifndef FURROW_PRESET_DIR
#define FURROW_PRESET_DIR "simlink/presets"
#endif

namespace furrow::simlink {

namespace {



// Everything the pass needs, built the same way for a fresh start and for a resume (a
// checkpoint restores state into an identically set-up world).
struct PassWorld {
  World world;
  int tool = -1;
  std::vector<int> bin;  // floor, x_min, x_max, y_min, y_max
  Vec3 tool_start;  // working point at t = 0
  std::int64_t steps = 0, record_every = 1;
  double dt = 0;
  // The pass proper starts after the rest (if any): its step and time there.
  std::int64_t first_step = 0;
  double start_time_s = 0;
  double rest_force_ratio = 0;
  double resting_sum = 0;  // share of the spheres at rest (or held by the window), summed over the records
  std::int64_t resting_records = 0;
  std::string ended_by = "travel";
  double engaged_travel_m = 0;  // PlacedTool::engaged_travel_m
  std::int64_t last_step() const { return first_step + steps; }
};

// The rest before bonding (SimPreset::rest_before_bonding_s; none in Table 1's presets), then
// the bonds and the tool's speed. Deterministic, so a resume repeats it exactly before loading
// its checkpoint. Without a rest nothing has stepped yet, so the world is what it would be with
// the bonds and speed given at set-up.
void rest_then_bond(PassWorld& pw, const SimRequest& rq, const Bed& bed) {
  World& w = pw.world;
  const double rest_s = rq.preset.rest_before_bonding_s;
  if (rest_s > 0) {
    w.set_local_damping(0.7);
    w.step(std::max<std::int64_t>(1, std::llround(checked_count(rest_s / pw.dt, kMaxSteps, "sim: rest", "steps"))));
    w.set_local_damping(0);
    pw.rest_force_ratio = unbalanced_force_ratio(w);
  }
  if (rq.preset.install_bonds) w.add_bonds(bed.bond_i, bed.bond_j);
  w.set_mesh_velocity(pw.tool, {rq.speed_mps, 0, 0});
  // Resting regions only from here: the rest above is the bed rebuilding its shear springs,
  // which freezing would cut short.
  w.set_resting(rq.preset.resting);
  ActiveWindowRule window = rq.preset.active_window;
  window.mesh = pw.tool;
  w.set_active_window(window);
  pw.first_step = w.steps_done();
  pw.start_time_s = w.time();
}

// The pass's step count, checked: travel / speed / time step must be a count the engine can
// step (a step of 1e-300 s or a crawl of 1e-300 m/s is refused, not wrapped).
std::int64_t pass_steps(const SimPreset& p, double speed_mps, double dt) {
  return std::int64_t(std::ceil(checked_count(p.travel_m / speed_mps / dt, kMaxSteps, "sim: travel / speed / time step", "steps")));
}

void build_pass(PassWorld& pw, const SimRequest& rq, const Bed& bed) {
  const SimPreset& p = rq.preset;
  World& w = pw.world;
  const PassMaterials mat = add_pass_soil(w, p, bed);
  const Vec3 bin = p.bed.bin_size_m;
  pw.bin = add_soil_bin(w, "bin", {0, 0, 0}, {bin.x, bin.y, std::max(bin.z, bed.info.surface_height_m + 0.01)}, mat.wall, true);
  PlacedTool placed = place_tool(p, bed, rq.depth_mm);
  TriangleMesh m;
  m.name = "tool";
  m.triangles = std::move(placed.triangles);
  pw.tool_start = placed.start;
  pw.engaged_travel_m = placed.engaged_travel_m;
  m.reference_point = pw.tool_start;
  // Held still until rest_then_bond gives it its speed (after the rest, if any).
  m.velocity = {};
  m.material = mat.tool;
  pw.tool = w.add_mesh(m);
  w.set_gravity({0, 0, -9.81});
  w.set_skin(p.skin_m);
  w.set_boundary_skin(p.boundary_skin_m);
  pw.dt = pass_time_step(p, w, bed);
  w.set_time_step(pw.dt);
  pw.steps = pass_steps(p, rq.speed_mps, pw.dt);
  pw.record_every = std::max<std::int64_t>(
      1, std::int64_t(std::llround(checked_count(p.record_interval_s / pw.dt, kMaxSteps, "sim: record interval", "steps"))));
  // The draft curve (seven series) stays in memory until the pass is written.
  check_allocation("sim", "draft-curve records", double(pw.steps / pw.record_every + 2), 7 * 8.0);
}

void record(const PassWorld& pw, DraftSeries& s) {
  const World& w = pw.world;
  const auto& load = w.boundaries().mesh_load(pw.tool);
  s.time_s.push_back(w.time() - pw.start_time_s);
  s.tool_x_m.push_back(pw.tool_start.x + w.boundaries().mesh_offset(pw.tool).x);
  s.draft_n.push_back(-load.force.x);  // the soil pushes the tool back: draft opposes travel
  s.vertical_n.push_back(load.force.z);
  s.lateral_n.push_back(load.force.y);
  const auto bc = w.bonds().counts();
  s.bonds_broken.push_back(std::int64_t(bc.broken_tensile + bc.broken_shear));
  s.far_wall_n.push_back(w.boundaries().wall_load(pw.bin[2]).force.x);
  s.bin_drag_n.push_back(w.boundaries().wall_load(pw.bin[0]).force.x + w.boundaries().wall_load(pw.bin[1]).force.x + w.boundaries().wall_load(pw.bin[3]).force.x +
                       w.boundaries().wall_load(pw.bin[4]).force.x);
}

std::string request_key(const SimRequest& rq) {
  return nlohmann::json{{"depth_mm", rq.depth_mm}, {"speed_mps", rq.speed_mps}, {"preset", rq.preset.to_json()}}.dump();
}

void write_checkpoint(const std::filesystem::path& file, const SimRequest& rq, const PassWorld& pw, const DraftSeries& s) {
  const auto tmp = file.string() + ".tmp." + std::to_string(::getpid());
  {
    h5::File f(tmp, h5::File::Mode::create_truncate);
    const auto root = f.root();
    root.set_attr("request", request_key(rq));
    pw.world.save_checkpoint(root.create_group("world"));
    s.write(root.create_group("draft"));
  }
  std::filesystem::rename(tmp, file);
}

ActiveWindowRule window_from_json(const JsonObject& r) {
  r.only({"enabled", "reach_m", "ahead_m", "update_m", "settle_speed_mps"});
  ActiveWindowRule w;
  w.enabled = r.boolean_or("enabled", true);
  w.reach_m = r.number_or("reach_m", w.reach_m);
  if (!(w.reach_m > 0 && w.reach_m <= 2)) r.fail("reach_m", "must be in (0, 2] m");
  w.ahead_m = r.number_or("ahead_m", w.ahead_m);
  if (!(w.ahead_m >= 0 && w.ahead_m <= 5)) r.fail("ahead_m", "must be in [0, 5] m");
  w.update_m = r.number_or("update_m", w.update_m);
  if (!(w.update_m > 0 && 4 * w.update_m <= w.reach_m)) r.fail("update_m", "must be > 0 and at most a quarter of reach_m");
  w.settle_speed_mps = r.number_or("settle_speed_mps", w.settle_speed_mps);
  if (!(w.settle_speed_mps >= 0 && w.settle_speed_mps <= 10)) r.fail("settle_speed_mps", "must be in [0, 10] m/s");
  return w;
}

StopRule stop_rule_from_json(const JsonObject& r, double travel_m) {
  r.only({"enabled", "relative_sem", "min_travel_m", "check_every_m", "min_steady_samples"});
  StopRule q;
  q.enabled = r.boolean_or("enabled", true);
  q.relative_sem = r.number_or("relative_sem", q.relative_sem);
  if (!(q.relative_sem > 0 && q.relative_sem < 1)) r.fail("relative_sem", "must be in (0, 1): a share of the mean");
  q.min_travel_m = r.number_or("min_travel_m", std::min(q.min_travel_m, travel_m));
  if (!(q.min_travel_m > 0 && q.min_travel_m <= travel_m)) r.fail("min_travel_m", "must be > 0 and no more than travel_m");
  q.check_every_m = r.number_or("check_every_m", q.check_every_m);
  if (!(q.check_every_m > 0 && q.check_every_m <= travel_m)) r.fail("check_every_m", "must be > 0 and no more than travel_m");
  q.min_steady_samples = std::size_t(r.integer_in("min_steady_samples", (long long)(q.min_steady_samples), 20, 10'000'000));
  return q;
}

}  // namespace

nlohmann::json SimPreset::to_json() const {
  nlohmann::json j = {{"name", name},
          {"description", description},
          {"bed", bed.to_json()},
          {"tool", tool.to_json()},
          {"tool_contact", tool_contact.to_json()},
          {"time_step_s", time_step_s},
          {"time_step_safety", time_step_safety},
          {"record_interval_s", record_interval_s},
          {"start_clearance_m", start_clearance_m},
          {"travel_m", travel_m},
          {"snapshot_interval_s", snapshot_interval_s},
          {"skin_m", skin_m},
          {"boundary_skin_m", boundary_skin_m}};
  // Written only when set, so the printed presets' requests and files are what they were.
  if (rest_before_bonding_s > 0) j["rest_before_bonding_s"] = rest_before_bonding_s;
  if (mirror_bed_along_travel) j["mirror_bed_along_travel"] = true;
  if (!install_bonds) j["bonds"] = "none";
  if (resting.enabled)
    j["resting"] = {
        {"distance_m", resting.distance_m}, {"time_s", resting.time_s}, {"wake_distance_m", resting.wake_distance_m}};
  if (active_window.enabled)
    j["active_window"] = {{"reach_m", active_window.reach_m},
                          {"ahead_m", active_window.ahead_m},
                          {"update_m", active_window.update_m},
                          {"settle_speed_mps", active_window.settle_speed_mps}};
  if (steady_from_engagement) j["steady_from"] = "engagement";
  if (stop_rule.enabled)
    j["stop_rule"] = {{"relative_sem", stop_rule.relative_sem},
                      {"min_travel_m", stop_rule.min_travel_m},
                      {"check_every_m", stop_rule.check_every_m},
                      {"min_steady_samples", stop_rule.min_steady_samples}};
  return j;
}

SimPreset SimPreset::from_json(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base) {
  const JsonObject o(j, where);
  o.only({"name", "description", "bed", "tool", "tool_contact", "time_step_s", "time_step_safety", "record_interval_s",
          "start_clearance_m", "travel_m", "snapshot_interval_s", "skin_m", "boundary_skin_m", "rest_before_bonding_s",
          "mirror_bed_along_travel", "bonds", "resting", "active_window", "stop_rule", "steady_from"});
  SimPreset p;
  p.name = o.string("name");
  p.description = o.string_or("description", "");
  p.bed = BedSpec::from_json(o.get("bed"), where + ": bed");
  p.tool = o.has("tool") ? ToolSpec::from_json(o.get("tool"), where + ": tool", base) : ToolSpec{};
  p.tool_contact = ContactLaw::Params::from_json(o.object("tool_contact"));
  p.time_step_s = o.number_or("time_step_s", 0);
  if (p.time_step_s < 0) o.fail("time_step_s", "must be >= 0 (0 = the bed's)");
  p.time_step_safety = o.number_or("time_step_safety", p.time_step_safety);  // the struct's default
  if (!(p.time_step_safety > 0 && p.time_step_safety <= 1))
    o.fail("time_step_safety", "must be in (0, 1]: the fraction of the stable limit used when no step is given");
  p.record_interval_s = o.number_or("record_interval_s", 1e-3);
  if (!(p.record_interval_s > 0 && p.record_interval_s <= 1e-3))
    o.fail("record_interval_s", "must be in (0, 0.001]: the draft curve is recorded at 1 kHz or finer");
  p.start_clearance_m = o.number_or("start_clearance_m", 0.02);
  if (p.start_clearance_m < 0) o.fail("start_clearance_m", "must be >= 0");
  p.travel_m = o.number("travel_m");
  if (!(p.travel_m > 0 && p.travel_m <= p.bed.bin_size_m.x))
    o.fail("travel_m", "must be > 0 and no more than the bin's length (" + std::to_string(p.bed.bin_size_m.x) + " m)");
  p.snapshot_interval_s = o.number_or("snapshot_interval_s", 0);
  if (!(p.snapshot_interval_s >= 0)) o.fail("snapshot_interval_s", "must be >= 0 (0 = no snapshots)");
  p.skin_m = o.number_or("skin_m", 0);
  if (p.skin_m < 0) o.fail("skin_m", "must be >= 0 (0 = 0.2 x the smallest radius)");
  p.boundary_skin_m = o.number_or("boundary_skin_m", 0);
  if (p.boundary_skin_m < 0) o.fail("boundary_skin_m", "must be >= 0 (0 = skin_m)");
  p.mirror_bed_along_travel = o.boolean_or("mirror_bed_along_travel", false);
  {
    const std::string from = o.string_or("steady_from", "start");
    if (from != "start" && from != "engagement")
      o.fail("steady_from", "must be \"start\" (the window anywhere on the curve) or \"engagement\" (once the whole tool is in)");
    p.steady_from_engagement = from == "engagement";
  }
  {
    const std::string bonds = o.string_or("bonds", "bed");
    if (bonds != "bed" && bonds != "none") o.fail("bonds", "must be \"bed\" (the bed's bonds installed) or \"none\"");
    p.install_bonds = bonds == "bed";
  }
  p.rest_before_bonding_s = o.number_or("rest_before_bonding_s", 0);
  if (!(p.rest_before_bonding_s >= 0 && p.rest_before_bonding_s <= 1))
    o.fail("rest_before_bonding_s", "must be in [0, 1] s (0 = bonds at once)");
  if (o.has("resting")) {
    const JsonObject r = o.object("resting");
    r.only({"enabled", "distance_m", "time_s", "wake_distance_m"});
    p.resting.enabled = r.boolean_or("enabled", true);
    p.resting.distance_m = r.number_or("distance_m", p.resting.distance_m);
    if (!(p.resting.distance_m > 0 && p.resting.distance_m < 0.01)) r.fail("distance_m", "must be in (0, 0.01) m");
    p.resting.time_s = r.number_or("time_s", p.resting.time_s);
    if (!(p.resting.time_s > 0 && p.resting.time_s <= 1)) r.fail("time_s", "must be in (0, 1] s");
    p.resting.wake_distance_m = r.number_or("wake_distance_m", 0);
    if (!(p.resting.wake_distance_m >= 0 && p.resting.wake_distance_m <= p.resting.distance_m))
      r.fail("wake_distance_m", "must be in [0, distance_m] (0 = a quarter of distance_m)");
  }
  if (o.has("active_window")) p.active_window = window_from_json(o.object("active_window"));
  if (o.has("stop_rule")) p.stop_rule = stop_rule_from_json(o.object("stop_rule"), p.travel_m);
  if (p.resting.enabled && p.active_window.enabled)
    o.fail("active_window", "resting regions and the active window cannot both be on");
  return p;
}

std::filesystem::path preset_dir() {
  if (const char* e = std::getenv("FURROW_PRESET_DIR"); e && *e) return e;
  // Installed (cmake --install, the .deb): <prefix>/bin/furrow next to <prefix>/share/furrow.
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "furrow" / "presets";
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  return FURROW_PRESET_DIR;  // the source tree's, for a binary in its build folder
}

SimPreset SimPreset::load(const std::string& name_or_file) {
  std::filesystem::path file = name_or_file;
  const bool is_name = name_or_file.find('/') == std::string::npos && file.extension() != ".json";
  if (is_name) {
    file = preset_dir() / (name_or_file + ".json");
    if (!std::filesystem::exists(file)) {
      std::string known;
      if (std::filesystem::is_directory(preset_dir()))
        for (const auto& e : std::filesystem::directory_iterator(preset_dir()))
          if (e.path().extension() == ".json") known += (known.empty() ? "" : ", ") + e.path().stem().string();
      throw Error("preset '" + name_or_file + "' not found in " + preset_dir().string() + " (known: " + known + ")");
    }
  }
  return from_json(read_json_file(file), file.string(), file.parent_path());
}


namespace {

// Continues from the request's checkpoint when there is one (the world set up the same way).
bool resume(PassWorld& pw, const SimRequest& rq, DraftSeries& s) {
  if (rq.resume_from.empty() || !std::filesystem::exists(rq.resume_from)) return false;
  // The same check as a checkpoint uploaded to the daemon: it may have come from a worker.
  check_pass_checkpoint(rq.resume_from);
  h5::File f(rq.resume_from, h5::File::Mode::read_only);
  const auto root = f.root();
  if (root.attr_string("request") != request_key(rq))
    throw Error(rq.resume_from.string() + ": the checkpoint belongs to another simulation (depth, speed or preset differ)");
  pw.world.load_checkpoint(root.open_group("world"));
  s = DraftSeries::read(root.open_group("draft"));
  return true;
}

// Optional snapshots: OUT.snapshots.h5 with OUT.xdmf for ParaView; a resumed run starts a new
// series from where it resumes.
struct Snapshots {
  std::int64_t every = 0, next = 0;
  std::filesystem::path path;
  std::optional<h5::File> file;
  std::optional<h5::Group> group;
  std::vector<SnapshotEntry> index;

  Snapshots(const SimRequest& rq, const PassWorld& pw) {
    if (!(rq.preset.snapshot_interval_s > 0)) return;
    every = std::max<std::int64_t>(1, std::llround(rq.preset.snapshot_interval_s / pw.dt));
    next = (pw.world.steps_done() / every + 1) * every;
    path = rq.out;
    path.replace_extension(".snapshots.h5");
    if (rq.out.has_parent_path()) std::filesystem::create_directories(rq.out.parent_path());
    file.emplace(path, h5::File::Mode::create_truncate);
    group.emplace(file->root().create_group("snapshots"));
    take(pw.world);
  }
  void take(const World& w) {
    index.push_back(write_snapshot(*group, index.size(), w));
  }
  void after_step(const World& w) {
    if (every <= 0 || w.steps_done() < next) return;
    take(w);
    next = (w.steps_done() / every + 1) * every;
  }
  void finish(const SimRequest& rq) {
    if (every <= 0) return;
    group.reset();
    file.reset();
    auto xdmf = rq.out;
    xdmf.replace_extension(".xdmf");
    write_xdmf(xdmf, path.filename().string(), index);
  }
};

// The steady window of the curve so far, by the preset's rule: MSER-5 over the whole curve, or
// from the record at which the whole tool is in the soil.
analysis::SteadyState steady_window(const SimPreset& p, const PassWorld& pw, const DraftSeries& s) {
  if (!p.steady_from_engagement) return analysis::mser5(s.draft_n);
  return analysis::mser5_from(s.draft_n, SteadyFigures::engagement_record(s.tool_x_m, pw.engaged_travel_m));
}

// The stopping rule (StopRule): checked on fixed records (every check_every_m of travel), so
// that a resumed pass checks where the whole one did.
struct StopCheck {
  const StopRule& rule;
  const SimPreset& preset;
  const PassWorld& pw;
  std::size_t every = 1, first = 0;
  StopCheck(const SimRequest& rq, const PassWorld& pw) : rule(rq.preset.stop_rule), preset(rq.preset), pw(pw) {
    if (!rule.enabled) return;
    const double record_m = rq.speed_mps * pw.dt * double(pw.record_every);
    every = std::max<std::size_t>(1, std::size_t(std::llround(rule.check_every_m / record_m)));
    // Never before the whole tool is in the soil: a curve still rising as the shank enters
    // can pass MSER's test and a loose target, and its mean is not the tool's draft.
    first = std::size_t(std::ceil(std::max(rule.min_travel_m, pw.engaged_travel_m) / record_m));
  }
  bool mean_known(const DraftSeries& s) const {
    const std::size_t k = s.draft_n.size() - 1;  // records after the first (t = 0)
    if (!rule.enabled || k < first || k % every != 0) return false;
    const auto st = steady_window(preset, pw, s);
    if (!st.levels_off() || st.count < rule.min_steady_samples) return false;
    return analysis::batch_means_sem(s.draft_n, st.start_index) <= rule.relative_sem * std::abs(st.mean);
  }
};

// Drives the tool through its travel, recording the draft every record interval, with progress
// (bar and callback) and checkpoints.
void drive(PassWorld& pw, const SimRequest& rq, DraftSeries& s, bool resumed) {
  const double bed_share = 0.3;  // the bed part of the progress is done either way once here
  std::optional<ProgressBar> bar;
  if (rq.progress_bar) bar.emplace("sim " + std::to_string(int(rq.depth_mm)) + " mm", double(pw.steps));
  if (!resumed) record(pw, s);
  Snapshots snaps(rq, pw);
  auto last_report = std::chrono::steady_clock::now(), last_ckpt = last_report;
  auto done_fraction = [&] { return double(pw.world.steps_done() - pw.first_step) / double(pw.steps); };
  const StopCheck stop(rq, pw);
  while (pw.world.steps_done() < pw.last_step()) {
    pw.world.step(std::min(pw.record_every, pw.last_step() - pw.world.steps_done()));
    record(pw, s);
    if (stop.mean_known(s)) {
      pw.ended_by = "target";
      if (bar) bar->update(double(pw.steps));
      break;
    }
    pw.resting_sum += double(pw.world.resting().count()) / double(std::max<std::size_t>(1, pw.world.num_particles()));
    ++pw.resting_records;
    snaps.after_step(pw.world);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report > std::chrono::milliseconds(250) || pw.world.steps_done() == pw.last_step()) {
      last_report = now;
      if (bar) bar->update(done_fraction() * double(pw.steps));
      if (rq.progress) rq.progress(bed_share + (1 - bed_share) * done_fraction(), "pass");
    }
    if (!rq.checkpoint.empty() && now - last_ckpt > std::chrono::duration<double>(rq.checkpoint_every_s)) {
      last_ckpt = now;
      write_checkpoint(rq.checkpoint, rq, pw, s);
      if (rq.progress) rq.progress(bed_share + (1 - bed_share) * done_fraction(), "checkpoint");
    }
  }
  if (bar) bar->finish();
  snaps.finish(rq);
}

SimSummary summarise(const PassWorld& pw, const SimRequest& rq, const DraftSeries& s, const Bed& bed) {
  SimSummary out;
  out.depth_mm = rq.depth_mm;
  out.speed_mps = rq.speed_mps;
  out.preset = rq.preset.name;
  out.duration_s = pw.world.time() - pw.start_time_s;
  out.samples = s.time_s.size();
  // Steady state: MSER-5 over the whole curve (the rise is the warm-up it truncates), or from
  // the tool's engagement if the preset says so.
  const auto st = steady_window(rq.preset, pw, s);
  static_cast<SteadyFigures&>(out) = SteadyFigures::of(st, s.time_s);
  out.steady_sem_n = analysis::batch_means_sem(s.draft_n, st.start_index);
  double sv = 0, sl = 0;
  for (std::size_t i = st.start_index; i < s.time_s.size(); ++i) sv += s.vertical_n[i], sl += s.lateral_n[i];
  const double cnt = double(s.time_s.size() - st.start_index);
  out.mean_vertical_n = cnt > 0 ? sv / cnt : 0;
  out.mean_lateral_n = cnt > 0 ? sl / cnt : 0;
  out.bonds_total = pw.world.bonds().size();
  const auto bc = pw.world.bonds().counts();
  out.bonds_broken = bc.broken_tensile + bc.broken_shear;
  // The tool's front reaches the soil (the entry wall, x = 0) after start_clearance_m of travel.
  for (std::size_t k = 0; k < s.time_s.size(); ++k) {
    out.bonds_broken_before_tool = std::size_t(s.bonds_broken[k]);
    if (s.tool_x_m[k] - pw.tool_start.x >= rq.preset.start_clearance_m) break;
  }
  out.rest_force_ratio = pw.rest_force_ratio;
  out.bed_info = bed.info;
  out.bed = bed.info.to_json();
  out.neighbour_rebuilds = std::int64_t(pw.world.neighbours().builds());
  out.resting_share = pw.resting_records > 0 ? pw.resting_sum / double(pw.resting_records) : 0;
  out.rest_events = pw.world.resting().rest_events();
  out.wake_events = pw.world.resting().wake_events();
  const ActiveWindow& win = pw.world.active_window();
  if (win.on()) {  // the held spheres are resting's rows: the share is the window's
    out.window_held_share = out.resting_share;
    out.resting_share = 0;
  }
  out.window_activations = win.activations();
  out.window_holds = win.holds();
  out.ended_by = pw.ended_by;
  out.travel_done_m = s.tool_x_m.empty() ? 0 : s.tool_x_m.back() - s.tool_x_m.front();
  out.engaged_travel_m = pw.engaged_travel_m;
  return out;
}

void write_result(const PassWorld& pw, const SimRequest& rq, const SimSummary& out, DraftSeries&& s) {
  PassResult result;
  static_cast<DraftSeries&>(result) = std::move(s);
  result.depth_mm = rq.depth_mm;
  result.speed_mps = rq.speed_mps;
  result.preset = rq.preset.name;
  static_cast<SteadyFigures&>(result) = out;
  result.time_step_s = pw.dt;
  result.preset_json = rq.preset.to_json().dump();
  result.summary_json = out.to_json().dump();
  for (const auto& t : pw.world.boundaries().mesh(pw.tool).triangles)
    for (const Vec3& v : {t.a, t.b, t.c}) result.tool_triangles_m.insert(result.tool_triangles_m.end(), {v.x, v.y, v.z});
  result.write(rq.out);
}

}  // namespace

PassMaterials add_pass_soil(World& w, const SimPreset& p, const Bed& bed) {
  PassMaterials mat;
  // One soil material per band level (one without a band), each level's contacts by the band's
  // stiffness rule (soil_band.hpp).
  mat.soil_levels = add_soil_levels(w, p.bed.band, p.bed.density_kg_per_m3, p.bed.soil, p.bed.bond);
  mat.soil = mat.soil_levels[0];
  mat.wall = w.add_material({"wall", 7850});
  mat.tool = w.add_material({"tool", 7850});
  set_soil_levels_contact(w, p.bed.band, mat.soil_levels, mat.wall, p.bed.wall);
  set_soil_levels_contact(w, p.bed.band, mat.soil_levels, mat.tool, p.tool_contact);
  const double length = p.bed.bin_size_m.x;
  for (std::size_t i = 0; i < bed.x.size(); ++i) {
    SphereSpec s;
    s.position = {p.mirror_bed_along_travel ? length - bed.x[i] : bed.x[i], bed.y[i], bed.z[i]};
    s.radius = bed.radius[i];
    s.material = mat.soil_levels[std::size_t(bed.level_of(i))];
    w.add_sphere(s);
  }
  return mat;
}

PlacedTool place_tool(const SimPreset& p, const Bed& bed, double depth_mm) {
  PlacedTool out;
  out.triangles = p.tool.placed_triangles();
  double front = -1e300;
  for (const auto& t : out.triangles) front = std::max({front, t.a.x, t.b.x, t.c.x});
  const double depth_m = depth_mm / 1000.0;
  if (!(depth_m > 0) || depth_m >= bed.info.surface_height_m - 2 * bed.info.radius_max_m)
    throw Error("sim: depth " + std::to_string(depth_mm) + " mm does not fit the bed (surface at " +
                std::to_string(bed.info.surface_height_m * 1000) + " mm above the floor)");
  out.start = {-p.start_clearance_m - front, 0.5 * p.bed.bin_size_m.y, bed.info.surface_height_m - depth_m};
  double rear = 0;  // the rearmost x of the tool below the surface, placed
  for (auto& t : out.triangles) {
    t.a += out.start;
    t.b += out.start;
    t.c += out.start;
    for (const Vec3& v : {t.a, t.b, t.c})
      if (v.z < bed.info.surface_height_m) rear = std::min(rear, v.x);
  }
  out.engaged_travel_m = -rear;
  return out;
}

double pass_time_step(const SimPreset& p, const World& w, const Bed& bed) {
  if (p.time_step_s > 0) return p.time_step_s;
  if (p.bed.time_step_s > 0) return p.bed.time_step_s;
  return p.time_step_safety * w.stable_time_step(p.install_bonds && !bed.bond_i.empty());
}

SimSummary run_subsoiler(const SimRequest& rq) {
  if (!(rq.speed_mps > 0)) throw Error("sim: speed must be > 0 m/s");
  if (rq.out.empty()) throw Error("sim: no output file given");
  if (rq.threads > 0) omp_set_num_threads(rq.threads);
  // A step given outright is checked before the bed is built (an automatic one, after).
  const double given_dt = rq.preset.time_step_s > 0 ? rq.preset.time_step_s : rq.preset.bed.time_step_s;
  if (given_dt > 0) pass_steps(rq.preset, rq.speed_mps, given_dt);
  const auto t0 = std::chrono::steady_clock::now();
  const auto cache = rq.bed_cache_dir.empty() ? default_bed_cache_dir() : rq.bed_cache_dir;
  auto bed_progress = [&](double f, const std::string& stage) {
    if (rq.progress) rq.progress(0.3 * f, "bed:" + stage);
  };
  const Bed bed = build_bed(rq.preset.bed, cache, rq.threads, bed_progress);
  PassWorld pw;
  build_pass(pw, rq, bed);
  rest_then_bond(pw, rq, bed);
  DraftSeries s;
  const bool resumed = resume(pw, rq, s);
  drive(pw, rq, s, resumed);
  SimSummary out = summarise(pw, rq, s, bed);
  out.resumed = resumed;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_result(pw, rq, out, std::move(s));
  if (!rq.checkpoint.empty()) std::filesystem::remove(rq.checkpoint);
  if (rq.progress) rq.progress(1.0, "done");
  return out;
}

DraftCurve read_draft_curve(const std::filesystem::path& result_h5) { return PassResult::read(result_h5); }

}  // namespace furrow::simlink
