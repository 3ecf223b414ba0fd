#pragma once
// The study's simulation: a bonded soil bed in the bin, the arc subsoiler driven through it at a
// depth and speed, and the draft curve with its steady-state mean (docs/subsoiler.md).
//
//   SimPreset preset = SimPreset::load("quick");          // or a JSON file
//   SimRequest req{.depth_mm = 220, .speed_mps = 1.0, .preset = preset, .out = "r.h5"};
//   SimSummary s = run_subsoiler(req);                    // s.steady_mean_n ...
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/geometry.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/dem/vec3.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/simlink/soil_band.hpp"

namespace furrow {
class JsonObject;  // furrow/common/json_file.hpp
}

namespace furrow::simlink {


// ---- soil beds -------------------------------------------------------------------------------

struct BedSpec {
  Vec3 bin_size_m{1.0, 0.5, 1.0};  // x = travel, y = across, z = up; rigid walls, open top
  double radius_min_m = 0.0053;
  double radius_ratio = 3.0;        // largest / smallest, radii uniform in between
  std::int64_t count = 47832;       // spheres generated (levelling removes those above the level)
  double porosity = 0.40;           // target, measured in the bed's interior (docs/subsoiler.md)
  double density_kg_per_m3 = 2760;
  ContactLaw::Params soil;               // soil-soil contact
  ContactLaw::Params wall;               // soil-wall contact
  ParallelBondModel bond;
  double level_height_m = 0;        // 0: the highest level the settled bed fills everywhere
  std::uint64_t seed = 1;
  double time_step_s = 0;           // 0: 0.35 x the stable limit (the settle)
  // Settled when the mean unbalanced force over the mean sphere weight falls below this.
  double settle_force_ratio = 0.01;
  std::int64_t settle_max_steps = 400000;
  // Where the spheres start their frictionless pour: "lattice" (a loose cubic lattice, pitch
  // just over the largest diameter) or "random" (placed at random without overlap in a column
  // at solid fraction 0.27, under half the lattice's height: a shorter fall for big beds).
  std::string deposit = "lattice";
  // The radii are re-scaled until the interior porosity is this close to the target (each try
  // is a settle with friction: on the paper bed about a quarter of an hour).
  double porosity_tolerance = 0.003;
  // Finer spheres along the tool's path (soil_band.hpp); `count` is then the count of the bed
  // without the band, and each strip holds count x its share of the width / factor^3.
  BedBand band;

  nlohmann::json to_json() const;
  static BedSpec from_json(const nlohmann::json& j, const std::string& where);
  std::string hash() const;  // of everything that builds the bed (hex)
};

struct BedInfo {
  std::filesystem::path file;   // the cached HDF5 bed
  bool from_cache = false;
  double porosity = 0;          // achieved, interior measurement
  double surface_height_m = 0;  // levelled surface
  double radius_min_m = 0, radius_max_m = 0;  // achieved (after the porosity adjustment)
  std::size_t spheres = 0, contacts = 0, bonds = 0;
  std::int64_t settle_steps = 0;
  double unbalanced_force_ratio = 0;  // at the end of settling, before bonding
  double build_wall_time_s = 0;
  // With a band: its spheres and their mean diameter (what resolves the tool's point).
  std::size_t band_spheres = 0;
  double band_mean_diameter_m = 0;
  nlohmann::json to_json() const;
};

// A settled, levelled, bonded bed as stored: sphere positions and radii and the bonded pairs.
struct Bed {
  BedInfo info;
  std::vector<double> x, y, z, radius;
  std::vector<std::int32_t> bond_i, bond_j;  // indices into the sphere arrays
  std::vector<std::int32_t> level;  // each sphere's band level (BedBand); empty: all level 0
  int level_of(std::size_t i) const { return level.empty() ? 0 : level[i]; }
};

using ProgressFn = std::function<void(double fraction, const std::string& stage)>;

// How far a settle is, in [0, 1]: the larger of the steps' share of the step limit and the
// unbalanced-force ratio's way from its first value down to the limit on a log scale (it falls
// roughly exponentially), so a bar moves while the bed settles instead of standing at the steps'
// share of a limit it will not reach. Never below `so_far` (a bar does not go back).
double settle_progress(double first_ratio, double ratio, double limit, std::int64_t done, std::int64_t max_steps,
                       double so_far = 0);

// Builds the bed, or loads it from cache_dir/<hash>.h5 when it is there.
Bed build_bed(const BedSpec& spec, const std::filesystem::path& cache_dir, int threads = 0,
              const ProgressFn& progress = {});
Bed read_bed(const std::filesystem::path& file);
// Porosity of the spheres' volume inside the box [lo, hi] (spheres cut exactly by the box).
double porosity_in_box(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                       const std::vector<double>& radius, Vec3 lo, Vec3 hi);

// ---- the tool --------------------------------------------------------------------------------

// An arc subsoiler: a shank whose leading edge is a circular arc (vertical at the top, turning
// forward to the point's rake at the bottom), with a straight vertical part above it, and a
// chisel point continuing the arc at the rake angle. x = travel direction, z = up, y = across;
// the point's lowest corner is at the origin. Two closed, outward-facing solids (shank, point).
struct SubsoilerSpec {
  double shank_thickness_m = 0.025;  // across travel (y)
  double shank_chord_m = 0.07;       // leading to trailing edge, normal to the arc
  double arc_radius_m = 0.55;
  double point_width_m = 0.06;       // across travel (y)
  double point_length_m = 0.18;
  double point_thickness_m = 0.02;
  double point_rake_deg = 23;        // point's angle to the horizontal
  double height_m = 0.65;            // lowest point of the chisel to the top of the shank
  int arc_segments = 24;

  nlohmann::json to_json() const;
  static SubsoilerSpec from_json(const nlohmann::json& j, const std::string& where);
  std::vector<Triangle> triangles() const;
};

// The tool as driven: triangles placed so that the working point (the lowest point) is at the
// origin, x forward.
struct ToolSpec {
  std::optional<std::filesystem::path> stl;  // empty: the parametric subsoiler
  double stl_scale = 1.0;                    // e.g. 0.001 for millimetres
  // Rotation of the STL about z, degrees, so that its travel direction becomes +x.
  double stl_yaw_deg = 0;
  std::optional<Vec3> stl_working_point;     // empty: the STL's lowest vertex
  SubsoilerSpec subsoiler;
  nlohmann::json to_json() const;
  static ToolSpec from_json(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base);
  std::vector<Triangle> placed_triangles() const;
};

// A side (x-z) and front (y-z) drawing of the mesh as SVG, in millimetres.
std::string tool_svg(const std::vector<Triangle>& tris);

// ---- presets and the run ---------------------------------------------------------------------

// A pass that stops when its mean is known (docs/subsoiler.md, "Stopping when the mean is
// known"): every check_every_m of travel past min_travel_m, the steady window of the curve so
// far (MSER-5, as the summary's) is found; when it levels off, holds at least min_steady_samples
// and its mean's standard error (batch means) is at most relative_sem of the mean, the pass ends.
// The checks fall on fixed records, so a resumed pass stops where the whole one would have.
struct StopRule {
  bool enabled = false;
  double relative_sem = 0.02;
  double min_travel_m = 0.3;
  double check_every_m = 0.01;
  std::size_t min_steady_samples = 100;
};

struct SimPreset {
  std::string name;
  std::string description;
  BedSpec bed;
  ToolSpec tool;
  ContactLaw::Params tool_contact;     // soil-steel
  double time_step_s = 0;         // 0: the bed's, else time_step_safety x the stable limit
  // 0.5, as in a scene: a study of dt in the quick pass (docs/subsoiler.md, "The time step")
  // found the draft the same from 0.25 to 0.7 within the flow's own scatter.
  double time_step_safety = 0.5;
  double record_interval_s = 1e-3;
  double start_clearance_m = 0.02;  // gap between the point and the bin's x_min wall at t = 0
  double travel_m = 0.8;            // distance the tool moves
  double snapshot_interval_s = 0;   // 0: none
  double skin_m = 0;                // Verlet skin of the sphere pairs in the pass; 0: the engine's
  double boundary_skin_m = 0;       // ... of the tool and bin entries; 0: skin_m
  // The pass world rests this long (local damping 0.7, the tool still outside the bin) before
  // the bed's bonds are installed and the tool starts: the bed file holds positions, not the
  // contacts' shear springs, so without a rest the bed slumps a few micrometres as they rebuild,
  // and bonds as stiff as the contacts break under it. 0 (Table 1's presets, as documented):
  // bonds at once.
  double rest_before_bonding_s = 0;
  // The bed mirrored along the travel (x -> bin length - x): the tool meets the same settled
  // bed from its other end, another arrangement of the same statistics, without a new bed to
  // settle. The replicas of a simulation use it (docs/calibration.md, "Replicas").
  bool mirror_bed_along_travel = false;
  // Whether the bed's bonds are installed ("bonds": "bed", the default) or not ("none": a soil
  // whose cohesion is in its contacts alone, cohesive_contact.hpp). The bed file lists its
  // touching pairs either way; the bond model is then unused.
  bool install_bonds = true;
  // Resting regions in the pass (world.hpp RestingRule; docs/subsoiler.md, "Resting regions"):
  // from the moment the tool starts, spheres that stay quiet are put to rest and cost nothing
  // until something moving comes near. JSON "resting": {"distance_m": .., "time_s": ..}; absent
  // or "enabled": false: off.
  RestingRule resting;
  // The active window (world.hpp ActiveWindowRule; docs/subsoiler.md, "The active window"): only
  // the spheres within reach_m of the tool are integrated, from the moment the tool starts.
  // JSON "active_window": {"reach_m": .., "update_m": .., "settle_speed_mps": ..}; absent or
  // "enabled": false: off. Its mesh is the tool's.
  ActiveWindowRule active_window;
  StopRule stop_rule;  // JSON "stop_rule": {...}; absent or "enabled": false: the whole travel
  // Where the steady window (MSER-5) may start: anywhere on the curve ("steady_from": "start",
  // the default, as the printed presets were measured), or only once the whole tool is in the
  // soil ("engagement": from engaged_travel_m on; a curve still rising as the shank enters can
  // pass MSER's test, and its mean is not the tool's draft). docs/subsoiler.md, "Presets".
  bool steady_from_engagement = false;

  nlohmann::json to_json() const;
  static SimPreset from_json(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base);
  // A name (paper, quick, test: simlink/presets/NAME.json) or a path to a JSON file.
  static SimPreset load(const std::string& name_or_file);
};
std::filesystem::path preset_dir();  // where the bundled presets live

struct SimRequest {
  double depth_mm = 220;
  double speed_mps = 1.0;
  SimPreset preset;
  std::filesystem::path out;                        // result HDF5 (docs/subsoiler.md)
  std::filesystem::path bed_cache_dir;              // empty: default_bed_cache_dir()
  int threads = 0;
  ProgressFn progress;                              // called from the stepping thread
  bool progress_bar = false;                        // a bar with ETA on stderr
  std::filesystem::path checkpoint;                 // empty: none
  double checkpoint_every_s = 30;                   // wall time between checkpoints
  std::filesystem::path resume_from;                // a checkpoint to continue from
};

// One pass's summary (furrow/sim_result/pass_summary.hpp; its `bed` is bed_info's JSON) with its
// bed as the study describes it.
struct SimSummary : PassSummary {
  BedInfo bed_info;
};

SimSummary run_subsoiler(const SimRequest& request);

// The pass's scene as run_subsoiler sets it up, for whoever must see the same one (the LIGGGHTS
// yardstick, bench/sim/liggghts_scene.cpp): the soil's materials, contacts, bond model and
// spheres added to `w` (the bed mirrored if the preset says so); the tool's triangles at t = 0,
// working point at the depth below the bed's surface, centred across the bin, its front
// start_clearance_m behind the entry wall; the time step (the preset's, the bed's, or
// time_step_safety x the world's stable limit with the bed's bonds to come).
struct PassMaterials {
  int soil = -1, wall = -1, tool = -1;  // soil: the spec's spheres (level 0)
  std::vector<int> soil_levels;         // every soil material, by band level
};
PassMaterials add_pass_soil(World& w, const SimPreset& p, const Bed& bed);
struct PlacedTool {
  std::vector<Triangle> triangles;
  Vec3 start;  // the working point at t = 0
  // The travel after which every part of the tool below the bed's surface is past the bin's
  // entry face (x = 0): the tool is wholly in the soil from there on. For the default
  // subsoiler the shank meets the surface 0.3-0.4 m behind the point's tip, so this is most of
  // a short bin's travel; a draft before it is the tool still entering.
  double engaged_travel_m = 0;
};
PlacedTool place_tool(const SimPreset& p, const Bed& bed, double depth_mm);
double pass_time_step(const SimPreset& p, const World& w_with_soil, const Bed& bed);

// The recorded curve of a result file, with its summary figures (furrow/sim_result/pass_result.hpp).
using DraftCurve = PassResult;
DraftCurve read_draft_curve(const std::filesystem::path& result_h5);

std::filesystem::path default_bed_cache_dir();  // $FURROW_BED_CACHE, else ~/.cache/furrow/beds

}  // namespace furrow::simlink
