#pragma once
// Scenes: a JSON description (docs/scene-format.md) turned into a ready World plus what to run
// and record. Every check (unknown keys, bad radii, overlapping particles, unstable time step,
// unreadable STL) happens here, before any step runs.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/dem/world.hpp"

namespace furrow::simlink {

struct RecordSpec {
  double interval_s = 0;  // 0 = 100 samples over the run
  std::vector<std::int64_t> particle_ids;
  std::vector<std::string> particle_fields;  // position, velocity, angular_velocity, force, torque
  bool boundaries = true;  // force and moment on every wall and mesh
  bool bonds = true;       // intact / broken counts
  bool contacts = true;    // contact counts
  bool energy = false;     // kinetic, elastic, potential
  double snapshot_interval_s = 0;  // 0 = no snapshots
};

struct CheckpointSpec {
  double interval_s = 0;  // 0 = only the final state (always written into the result file)
  std::filesystem::path file;
};

struct Scene {
  std::string name;
  World world;
  double duration_s = 0;
  double stable_time_step_s = 0;
  RecordSpec record;
  CheckpointSpec checkpoint;
  std::vector<std::string> warnings;  // printed by the runner (e.g. time step above the limit)
};

// Reads a scene file; relative paths inside (STL files) are relative to the file's folder.
Scene load_scene(const std::filesystem::path& file);
// The same from parsed JSON; `where` names it in errors.
Scene parse_scene(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base_dir);

// The soil bin: five (or six, closed) inward-facing rectangles of the box [lo, hi], named
// name.floor, name.x_min, name.x_max, name.y_min, name.y_max (and name.top). Returns their indices.
std::vector<int> add_soil_bin(World& w, const std::string& name, Vec3 lo, Vec3 hi, int material, bool open_top);

// Radii uniform in [r_min, r_max] on a cubic lattice filling [lo, hi] from the bottom up, with a
// deterministic generator (the same seed gives the same spheres on every platform).
struct BlockSpec {
  Vec3 lo, hi;
  double radius_min_m = 0, radius_max_m = 0;
  std::int64_t count = -1;  // -1 = fill the block
  int material = 0;
  std::uint64_t seed = 1;
  Vec3 velocity;
  double spacing_factor = 1.0;  // lattice pitch = 2 r_max x this
  double jitter = 0.5;          // random shift, as a fraction of the free room in a lattice cell
};
std::size_t add_block(World& w, const BlockSpec& b);

// What the engine holds per sphere (state, lists, contact history), for checking a request
// against the memory before it is made: measured 1.7 KiB a sphere on a bonded lattice (the
// peak RSS of `furrow dem run` at 20 000 and 80 000 spheres), rounded up.
inline constexpr double kBytesPerSphere = 2048;
// More steps than this is not a simulation anyone waits for (1e10 steps of even a thousand
// spheres is months); a ratio past it is a typo in a time step or a duration.
inline constexpr double kMaxSteps = 1e10;

}  // namespace furrow::simlink
