// Soil beds: deposition under gravity, porosity brought to the target by scaling the radii,
// settling to a stated criterion, levelling, bonding the touching pairs, and an HDF5 cache keyed
// by the hash of the spec (docs/subsoiler.md, "Soil beds").
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

#include "furrow/common/budget.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/hash.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/dem/scene.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"
#include "sphere_cloud.hpp"

namespace furrow::simlink {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Bumped whenever the builder changes, so old cached beds are not reused (4: the engine sorts
// its particles slab axis first, which changes the rounding of a settle and so the bed).
constexpr int kBedFormat = 4;

double unit(std::mt19937_64& g) { return unit_random(g); }

// The bed as plain arrays between the stages (each stage builds a fresh World from them).
using Spheres = SphereCloud;

struct Stage {
  World world;
  std::vector<int> walls;
};

// A world of the bed's spheres at rest in the bin (walls `wall_height` high); `level` is each
// sphere's band level (empty: all the spec's).
Stage make_world(const BedSpec& s, const Spheres& sp, const std::vector<std::int32_t>& level, double friction,
                 double wall_height, double dt) {
  Stage st;
  World& w = st.world;
  // Settled without the contact's cohesion and rolling resistance: a soil made cohesive before
  // it is packed stays loose; the pass switches them on (docs/subsoiler.md, "Soil beds").
  ContactLaw::Params soil_c = s.soil.without_parts(), wall_c = s.wall.without_parts();
  ContactLaw::set_friction(soil_c, friction);
  ContactLaw::set_friction(wall_c, std::min(ContactLaw::friction(wall_c), friction));
  const auto soil = add_soil_levels(w, s.band, s.density_kg_per_m3, soil_c, s.bond);
  const int wall = w.add_material({"wall", 7850});
  set_soil_levels_contact(w, s.band, soil, wall, wall_c);
  st.walls = add_soil_bin(w, "bin", {0, 0, 0}, {s.bin_size_m.x, s.bin_size_m.y, wall_height}, wall, true);
  if (level.empty()) {
    add_spheres(w, sp, soil[0]);
  } else {
    for (std::size_t i = 0; i < sp.x.size(); ++i) {
      SphereSpec q;
      q.position = {sp.x[i], sp.y[i], sp.z[i]};
      q.radius = sp.r[i];
      q.material = soil[std::size_t(level[i])];
      w.add_sphere(q);
    }
  }
  w.set_gravity({0, 0, -9.81});
  w.set_time_step(dt);
  return st;
}


// Steps until the force ratio stays under the limit (checked every `chunk` steps).
std::int64_t settle(World& w, const BedSpec& s, double ratio_limit, std::int64_t max_steps, double& ratio,
                    const std::function<void(double)>& tick) {
  const std::int64_t chunk = 500;
  std::int64_t done = 0;
  ratio = 1;
  double first = 0, shown = 0;
  while (done < max_steps) {
    w.step(chunk);
    done += chunk;
    ratio = unbalanced_force_ratio(w);
    if (first == 0) first = ratio;
    shown = settle_progress(first, ratio, ratio_limit, done, max_steps, shown);
    if (tick) tick(shown);
    if (ratio < ratio_limit) {
      if (std::getenv("FURROW_BED_VERBOSE")) std::fprintf(stderr, "bed: settled in %lld steps (ratio %.4f)\n", (long long)done, ratio);
      return done;
    }
  }
  throw Error("soil bed (seed " + std::to_string(s.seed) + "): not settled after " + std::to_string(max_steps) +
              " steps (force ratio " + std::to_string(ratio) + ", limit " + std::to_string(ratio_limit) +
              "); raise bed.settle_max_steps");
}

// Height below which the bed fills every column: the lowest, over columns about 4 r_max wide, of
// the highest sphere top in the column, less one largest diameter.
double filled_height(const Spheres& sp, const BedSpec& s, double rmax) {
  const int nx = std::max(1, int(s.bin_size_m.x / (4 * rmax))), ny = std::max(1, int(s.bin_size_m.y / (4 * rmax)));
  std::vector<double> top(std::size_t(nx) * ny, 0.0);
  for (std::size_t i = 0; i < sp.x.size(); ++i) {
    const int cx = std::clamp(int(sp.x[i] / s.bin_size_m.x * nx), 0, nx - 1);
    const int cy = std::clamp(int(sp.y[i] / s.bin_size_m.y * ny), 0, ny - 1);
    auto& t = top[std::size_t(cy) * nx + cx];
    t = std::max(t, sp.z[i] + sp.r[i]);
  }
  return *std::min_element(top.begin(), top.end()) - 2 * rmax;
}

// Volume of the part of a sphere inside a box: exact when wholly inside or outside, else a
// midpoint quadrature over the sphere's bounding cube (16^3 cells: about 1 % of one straddling
// sphere, and straddling spheres are a thin shell of the measured ones).
double sphere_in_box(Vec3 c, double r, Vec3 lo, Vec3 hi) {
  if (c.x - r >= lo.x && c.x + r <= hi.x && c.y - r >= lo.y && c.y + r <= hi.y && c.z - r >= lo.z && c.z + r <= hi.z)
    return 4.0 / 3.0 * kPi * r * r * r;
  if (c.x + r <= lo.x || c.x - r >= hi.x || c.y + r <= lo.y || c.y - r >= hi.y || c.z + r <= lo.z || c.z - r >= hi.z)
    return 0;
  constexpr int n = 16;
  const double h = 2 * r / n;
  int inside = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = c.x - r + (i + 0.5) * h, y = c.y - r + (j + 0.5) * h, z = c.z - r + (k + 0.5) * h;
        const double dx = x - c.x, dy = y - c.y, dz = z - c.z;
        if (dx * dx + dy * dy + dz * dz <= r * r && x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y && z >= lo.z &&
            z <= hi.z)
          ++inside;
      }
  // Scale by the sphere's exact volume over the quadrature's own count for the whole sphere,
  // so the discretisation error of the ball itself cancels.
  static const int whole = [] {
    int w = 0;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double x = -1 + (i + 0.5) * 2.0 / n, y = -1 + (j + 0.5) * 2.0 / n, z = -1 + (k + 0.5) * 2.0 / n;
          if (x * x + y * y + z * z <= 1) ++w;
        }
    return w;
  }();
  return 4.0 / 3.0 * kPi * r * r * r * double(inside) / double(whole);
}

struct MeasureBox {
  Vec3 lo, hi;
};
// The interior where porosity is measured: one largest diameter in from the walls and the floor
// and below the level (the layers at a wall are looser, a known wall effect).
MeasureBox interior(const BedSpec& s, double level, double rmax) {
  const double m = 2 * rmax;
  return {{m, m, m}, {s.bin_size_m.x - m, s.bin_size_m.y - m, level - m}};
}

std::vector<std::pair<std::int32_t, std::int32_t>> touching_pairs(const Spheres& sp) {
  // Cell list of pitch 2 r_max; a pair touches when its overlap is positive.
  const std::size_t n = sp.x.size();
  std::vector<std::pair<std::int32_t, std::int32_t>> out;
  if (n == 0) return out;
  const double rmax = *std::max_element(sp.r.begin(), sp.r.end());
  const double cell = 2 * rmax;
  double lx = 1e300, ly = 1e300, lz = 1e300, hx = -1e300, hy = -1e300, hz = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    lx = std::min(lx, sp.x[i]), ly = std::min(ly, sp.y[i]), lz = std::min(lz, sp.z[i]);
    hx = std::max(hx, sp.x[i]), hy = std::max(hy, sp.y[i]), hz = std::max(hz, sp.z[i]);
  }
  const int nx = int((hx - lx) / cell) + 1, ny = int((hy - ly) / cell) + 1, nz = int((hz - lz) / cell) + 1;
  auto cid = [&](std::size_t i, int& cx, int& cy, int& cz) {
    cx = int((sp.x[i] - lx) / cell), cy = int((sp.y[i] - ly) / cell), cz = int((sp.z[i] - lz) / cell);
  };
  std::vector<std::int32_t> start(std::size_t(nx) * ny * nz + 1, 0), list(n);
  for (std::size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cid(i, cx, cy, cz);
    ++start[(std::size_t(cz) * ny + cy) * nx + cx + 1];
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cid(i, cx, cy, cz);
    list[fill[(std::size_t(cz) * ny + cy) * nx + cx]++] = std::int32_t(i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cid(i, cx, cy, cz);
    std::vector<std::int32_t> found;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy, z = cz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
          const std::size_t c = (std::size_t(z) * ny + y) * nx + x;
          for (std::int32_t k = start[c]; k < start[c + 1]; ++k) {
            const std::int32_t j = list[k];
            if (std::size_t(j) <= i) continue;
            const double ddx = sp.x[j] - sp.x[i], ddy = sp.y[j] - sp.y[i], ddz = sp.z[j] - sp.z[i];
            const double rr = sp.r[i] + sp.r[j];
            if (ddx * ddx + ddy * ddy + ddz * ddz < rr * rr) found.push_back(j);
          }
        }
    std::sort(found.begin(), found.end());
    for (auto j : found) out.emplace_back(std::int32_t(i), j);
  }
  return out;
}

void write_bed(const std::filesystem::path& file, const Bed& b, const BedSpec& spec) {
  std::filesystem::create_directories(file.parent_path());
  // Written under a temporary name and renamed, so a reader never sees half a bed and two
  // builders racing for the same hash both end with a whole file: the name is the process's and
  // the write's own, since two threads of one process (replicas side by side) may race too.
  static std::atomic<unsigned> writes{0};
  const auto tmp = file.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(++writes);
  {
    h5::File f(tmp, h5::File::Mode::create_truncate);
    const auto root = f.root();
    root.set_attr("format", std::int64_t(kBedFormat));
    root.set_attr("hash", spec.hash());
    root.set_attr("spec_json", spec.to_json().dump());
    root.set_attr("info_json", b.info.to_json().dump());
    const auto g = root.create_group("spheres");
    g.write("x_m", b.x);
    g.write("y_m", b.y);
    g.write("z_m", b.z);
    g.write("radius_m", b.radius);
    const auto bg = root.create_group("bonds");
    bg.write("i", b.bond_i);
    bg.write("j", b.bond_j);
    if (!b.level.empty()) g.write("level", b.level);
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace

nlohmann::json BedSpec::to_json() const {
  nlohmann::json j = {{"bin_size_m", {bin_size_m.x, bin_size_m.y, bin_size_m.z}},
          {"radius_min_m", radius_min_m},
          {"radius_ratio", radius_ratio},
          {"count", count},
          {"porosity", porosity},
          {"density_kg_per_m3", density_kg_per_m3},
          {"soil_contact", soil.to_json()},
          {"wall_contact", wall.to_json()},
          {"bond", bond.to_json()},
          {"level_height_m", level_height_m},
          {"seed", seed},
          {"time_step_s", time_step_s},
          {"settle_force_ratio", settle_force_ratio},
          {"settle_max_steps", settle_max_steps}};
  // The default is left out, so beds built before the key existed keep their hash.
  if (deposit != "lattice") j["deposit"] = deposit;
  if (porosity_tolerance != 0.003) j["porosity_tolerance"] = porosity_tolerance;
  if (band.on()) j["band"] = band.to_json();
  return j;
}

BedSpec BedSpec::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only({"bin_size_m", "radius_min_m", "radius_ratio", "count", "porosity", "density_kg_per_m3", "soil_contact",
          "wall_contact", "bond", "level_height_m", "seed", "time_step_s", "settle_force_ratio", "settle_max_steps",
          "deposit", "porosity_tolerance", "band"});
  BedSpec s;
  const auto& b = o.get("bin_size_m");
  if (!b.is_array() || b.size() != 3 || !b[0].is_number() || !b[1].is_number() || !b[2].is_number())
    o.fail("bin_size_m", "must be [length, width, height] in m");
  s.bin_size_m = {b[0].get<double>(), b[1].get<double>(), b[2].get<double>()};
  if (!(s.bin_size_m.x > 0 && s.bin_size_m.y > 0 && s.bin_size_m.z > 0)) o.fail("bin_size_m", "every size must be > 0");
  s.radius_min_m = o.number("radius_min_m");
  if (!(s.radius_min_m > 0)) o.fail("radius_min_m", "must be > 0");
  s.radius_ratio = o.number_or("radius_ratio", 3.0);
  if (!(s.radius_ratio >= 1)) o.fail("radius_ratio", "must be >= 1 (largest / smallest)");
  s.count = o.integer("count");
  if (s.count < 10) o.fail("count", "must be at least 10");
  check_allocation(o.where() + ": count", "spheres", double(s.count), kBytesPerSphere);
  {
    // The deposit and the levelling grid the bin's footprint in cells of about one largest
    // diameter: a bin vast against its spheres is refused here, not in an allocation.
    const double h = 2 * s.radius_min_m * s.radius_ratio;
    check_allocation(o.where() + ": bin_size_m", "cells of the bin's footprint (one largest sphere diameter each)",
                     std::ceil(s.bin_size_m.x / h) * std::ceil(s.bin_size_m.y / h), 48);
    checked_count(s.bin_size_m.z / h, 1e6, o.where() + ": bin_size_m", "sphere diameters of height");
  }
  s.porosity = o.number("porosity");
  if (!(s.porosity > 0.2 && s.porosity < 0.7)) o.fail("porosity", "must be in (0.2, 0.7) for a sphere packing");
  s.density_kg_per_m3 = o.number("density_kg_per_m3");
  if (!(s.density_kg_per_m3 > 0)) o.fail("density_kg_per_m3", "must be > 0");
  s.soil = ContactLaw::Params::from_json(o.object("soil_contact"));
  s.wall = ContactLaw::Params::from_json(o.object("wall_contact"));
  s.bond = ParallelBondModel::from_json(o.object("bond"));
  s.level_height_m = o.number_or("level_height_m", 0);
  s.seed = std::uint64_t(o.integer_or("seed", 1));
  s.time_step_s = o.number_or("time_step_s", 0);
  if (s.time_step_s < 0) o.fail("time_step_s", "must be >= 0 (0 = automatic)");
  s.settle_force_ratio = o.number_or("settle_force_ratio", 0.01);
  if (!(s.settle_force_ratio > 0 && s.settle_force_ratio < 1)) o.fail("settle_force_ratio", "must be in (0, 1)");
  s.settle_max_steps = o.integer_in("settle_max_steps", 400000, 1000, static_cast<long long>(kMaxSteps));
  s.deposit = o.string_or("deposit", "lattice");
  if (s.deposit != "lattice" && s.deposit != "random") o.fail("deposit", "must be \"lattice\" or \"random\"");
  s.porosity_tolerance = o.number_or("porosity_tolerance", 0.003);
  if (!(s.porosity_tolerance > 0 && s.porosity_tolerance <= 0.01))
    o.fail("porosity_tolerance", "must be in (0, 0.01] (the bed's porosity is promised within 0.01 of the target)");
  if (const auto band = o.optional_object("band")) {
    s.band = BedBand::from_json(*band, s.bin_size_m.y, 2 * s.radius_min_m * s.radius_ratio);
    if (s.band.on() && s.deposit != "lattice") o.fail("band", "needs the \"lattice\" deposit");
  }
  return s;
}

std::string BedSpec::hash() const {
  // The canonical dump (sorted keys, shortest round-trip numbers) of everything that places the
  // spheres, plus the builder's format version.
  // The bond model is left out: bonds are installed after the last settle (between the touching
  // pairs, whatever their model), so beds that differ only in it are the same spheres and pairs.
  auto j = to_json();
  j.erase("bond");
  // Likewise the contacts' cohesion and rolling resistance: the bed is settled without them.
  j["soil_contact"] = soil.without_parts().to_json();
  j["wall_contact"] = wall.without_parts().to_json();
  return fnv1a_hex("bed-v" + std::to_string(kBedFormat) + ":" + j.dump());
}

nlohmann::json BedInfo::to_json() const {
  nlohmann::json j = {{"file", file.string()},
          {"from_cache", from_cache},
          {"porosity", porosity},
          {"surface_height_m", surface_height_m},
          {"radius_min_m", radius_min_m},
          {"radius_max_m", radius_max_m},
          {"spheres", spheres},
          {"contacts", contacts},
          {"bonds", bonds},
          {"settle_steps", settle_steps},
          {"unbalanced_force_ratio", unbalanced_force_ratio},
          {"build_wall_time_s", build_wall_time_s}};
  if (band_spheres > 0) j["band_spheres"] = band_spheres, j["band_mean_diameter_m"] = band_mean_diameter_m;
  return j;
}

double porosity_in_box(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                       const std::vector<double>& radius, Vec3 lo, Vec3 hi) {
  const double vol = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
  if (!(vol > 0)) throw Error("porosity: the measurement box is empty (bed too small for its largest spheres?)");
  double solid = 0;
  for (std::size_t i = 0; i < x.size(); ++i) solid += sphere_in_box({x[i], y[i], z[i]}, radius[i], lo, hi);
  return 1 - solid / vol;
}

Bed read_bed(const std::filesystem::path& file) {
  h5::File f(file, h5::File::Mode::read_only);
  const auto root = f.root();
  if (root.attr_int("format") != kBedFormat)
    throw Error(file.string() + ": bed format " + std::to_string(root.attr_int("format")) + " is not supported");
  Bed b;
  const auto info = nlohmann::json::parse(root.attr_string("info_json"));
  b.info.file = file;
  b.info.porosity = info.at("porosity");
  b.info.surface_height_m = info.at("surface_height_m");
  b.info.radius_min_m = info.at("radius_min_m");
  b.info.radius_max_m = info.at("radius_max_m");
  b.info.spheres = info.at("spheres");
  b.info.contacts = info.at("contacts");
  b.info.bonds = info.at("bonds");
  b.info.settle_steps = info.at("settle_steps");
  b.info.unbalanced_force_ratio = info.at("unbalanced_force_ratio");
  b.info.build_wall_time_s = info.at("build_wall_time_s");
  const auto g = root.open_group("spheres");
  b.x = g.read_doubles("x_m");
  b.y = g.read_doubles("y_m");
  b.z = g.read_doubles("z_m");
  b.radius = g.read_doubles("radius_m");
  const auto bg = root.open_group("bonds");
  b.bond_i = bg.read_int32("i");
  b.bond_j = bg.read_int32("j");
  if (g.exists("level")) b.level = g.read_int32("level");
  b.info.band_spheres = info.value("band_spheres", std::size_t(0));
  b.info.band_mean_diameter_m = info.value("band_mean_diameter_m", 0.0);
  if (b.x.size() != b.info.spheres || b.bond_i.size() != b.info.bonds || b.bond_j.size() != b.bond_i.size() ||
      (!b.level.empty() && b.level.size() != b.x.size()))
    throw Error(file.string() + ": bed arrays do not match its info (damaged file?)");
  return b;
}

double settle_progress(double first_ratio, double ratio, double limit, std::int64_t done, std::int64_t max_steps,
                       double so_far) {
  double f = max_steps > 0 ? double(done) / double(max_steps) : 0;
  if (first_ratio > limit && limit > 0 && ratio > 0)
    f = std::max(f, std::log(first_ratio / ratio) / std::log(first_ratio / limit));
  if (ratio <= limit) f = 1;
  return std::clamp(std::max(f, so_far), 0.0, 1.0);
}

namespace {

// A bed while it is built: the spheres, the scale of their radii against the spec's, the step,
// the last unbalanced force ratio and the steps taken so far; the level and porosity once known.
struct BedInProgress {
  Spheres sp;
  std::vector<std::int32_t> band_level;  // band level per sphere (empty without a band)
  double scale = 0, dt = 0, ratio = 1, level = 0, porosity = 0;
  std::int64_t steps = 0;
};

// Progress of the build, clamped to [0, 1], to the caller's function if there is one.
struct BuildProgress {
  const ProgressFn& progress;
  void operator()(double f, const std::string& stage) const {
    if (progress) progress(std::clamp(f, 0.0, 1.0), stage);
  }
};

// Deposition: the spheres, radii drawn at `scale` times the spec's, on a loose lattice above
// the bin or placed at random in a column of its footprint.
// With a band, each strip of the width has its own lattice, of pitch and radii x its factor and
// count x its share of the width / factor^3, so every strip holds the same solid per area and
// they pour to one height.
Spheres deposit_band(const BedSpec& spec, double scale, std::vector<std::int32_t>& level) {
  const double r_spec_min = spec.radius_min_m, r_spec_max = spec.radius_min_m * spec.radius_ratio;
  const double lx = spec.bin_size_m.x, width = spec.bin_size_m.y;
  std::mt19937_64 gen(spec.seed);
  Spheres sp;
  for (const auto& strip : spec.band.strips(width)) {
    const double f = spec.band.factor(strip.level), w = strip.y1 - strip.y0;
    const double pitch = 2.02 * r_spec_max * scale * f;
    const int nx = std::max(1, int(lx / pitch)), ny = std::max(1, int(w / pitch));
    const double px = lx / nx, py = w / ny;
    const auto n = std::int64_t(std::llround(double(spec.count) * (w / width) / (f * f * f)));
    for (std::int64_t k = 0; k < n; ++k) {
      const std::int64_t layer = k / (nx * ny), in = k % (nx * ny);
      const double r = scale * f * (r_spec_min + (r_spec_max - r_spec_min) * unit(gen));
      sp.x.push_back((double(in % nx) + 0.5) * px + (2 * unit(gen) - 1) * 0.4 * (0.5 * px - r));
      sp.y.push_back(strip.y0 + (double(in / nx) + 0.5) * py + (2 * unit(gen) - 1) * 0.4 * (0.5 * py - r));
      sp.z.push_back((double(layer) + 0.5) * pitch);
      sp.r.push_back(r);
      level.push_back(strip.level);
    }
  }
  return sp;
}

Spheres deposit(const BedSpec& spec, double scale, std::vector<std::int32_t>& level) {
  if (spec.band.on()) return deposit_band(spec, scale, level);
  const double r_spec_min = spec.radius_min_m, r_spec_max = spec.radius_min_m * spec.radius_ratio;
  Spheres sp;
  if (spec.deposit == "lattice") {
    std::mt19937_64 gen(spec.seed);
    const double rmax = r_spec_max * scale, pitch = 2.02 * rmax;
    const int nx = std::max(1, int(spec.bin_size_m.x / pitch)), ny = std::max(1, int(spec.bin_size_m.y / pitch));
    for (std::int64_t k = 0; k < spec.count; ++k) {
      const std::int64_t layer = k / (nx * ny), in = k % (nx * ny);
      const double r = scale * (r_spec_min + (r_spec_max - r_spec_min) * unit(gen));
      const double room = 0.5 * pitch - r;
      sp.x.push_back((double(in % nx) + 0.5) * pitch + (2 * unit(gen) - 1) * 0.4 * room);
      sp.y.push_back((double(in / nx) + 0.5) * pitch + (2 * unit(gen) - 1) * 0.4 * room);
      sp.z.push_back((double(layer) + 0.5) * pitch);
      sp.r.push_back(r);
    }
    return sp;
  }
  // Random sequential placement, largest first (the small ones then fill the gaps), in a
  // column of the bin's footprint at solid fraction 0.27 (below where random placement jams,
  // about 0.38, less for the layer a sphere's radius keeps off each wall), checked on a hash
  // grid of pitch 2 r_max.
  std::mt19937_64 gen(spec.seed);
  std::vector<double> radii;
  double vol = 0;
  for (std::int64_t k = 0; k < spec.count; ++k) {
    radii.push_back(scale * (r_spec_min + (r_spec_max - r_spec_min) * unit(gen)));
    vol += 4.0 / 3.0 * kPi * radii.back() * radii.back() * radii.back();
  }
  const double rmax = r_spec_max * scale, lx = spec.bin_size_m.x, ly = spec.bin_size_m.y;
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double lz = std::max(4 * rmax, vol / (0.27 * lx * ly));
  place_at_random(radii, rmax, {0, 0, 0}, {lx, ly, lz}, gen, sp, "soil bed (deposit \"random\"; try \"lattice\")");
  return sp;
}

// The pour: the deposited spheres fall to the floor with friction off, then settle with local
// damping until a loose criterion (the pour only has to be dense, not at rest: it is re-settled
// with friction next) or as many steps again as the fall took. Picks the step if the spec
// leaves it to the stable one.
void pour_without_friction(const BedSpec& spec, BedInProgress& b, double wall_h, double lattice_top,
                           const BuildProgress& report) {
  Stage st = make_world(spec, b.sp, b.band_level, 0.0, wall_h, 1e-6);
  if (!(b.dt > 0)) b.dt = 0.35 * st.world.stable_time_step();
  st.world.set_time_step(b.dt);
  const double dt = b.dt;
  // Falling spheres cross the default skin (0.2 r_min) every few steps; a skin of r_min
  // rebuilds the neighbour lists five times less often while the lattice is loose.
  st.world.set_skin(spec.radius_min_m * b.scale);
  // Free fall to the floor takes sqrt(2h/g).
  // (From a random column the highest sphere falls only to the packed bed's top, about
  // 0.27 / 0.64 of the column.)
  double fall_h = lattice_top;
  if (spec.deposit == "random") {
    double v = 0;
    for (double r : b.sp.r) v += 4.0 / 3.0 * kPi * r * r * r;
    fall_h = std::max(0.1 * lattice_top, lattice_top - v / (0.64 * spec.bin_size_m.x * spec.bin_size_m.y));
  }
  const double fall_s = std::sqrt(2 * fall_h / 9.81);
  // No criterion while the lattice is falling; progress (and so a cancel) every 500 steps.
  const std::int64_t fall_steps = std::int64_t(fall_s / dt);
  for (std::int64_t done = 0; done < fall_steps; done += 500) {
    st.world.step(std::min<std::int64_t>(500, fall_steps - done));
    report(0.2 * double(done) / double(fall_steps), "deposit");
  }
  b.steps += fall_steps;
  report(0.2, "deposit");
  st.world.set_local_damping(0.7);  // quasi-static settling (PFC's local damping), off in the run
  const std::int64_t cap = std::max<std::int64_t>(20000, std::int64_t(fall_s / dt));
  double first = 0, shown = 0;
  for (std::int64_t done = 0; done < cap; done += 500) {
    st.world.step(500);
    b.steps += 500;
    b.ratio = unbalanced_force_ratio(st.world);
    if (first == 0) first = b.ratio;
    shown = settle_progress(first, b.ratio, 5 * spec.settle_force_ratio, done + 500, cap, shown);
    report(0.2 + 0.2 * shown, "deposit");
    if (b.ratio < 5 * spec.settle_force_ratio) break;
  }
  if (std::getenv("FURROW_BED_VERBOSE"))
    std::fprintf(stderr, "bed: poured, force ratio %.4f after %lld steps\n", b.ratio, (long long)b.steps);
  b.sp = take_spheres(st.world);
}

// Porosity: measured in the interior below the level; the radii scaled and the bed re-settled
// with the real friction until it is within the tolerance of the target (at most 8 times).
void reach_porosity(const BedSpec& spec, BedInProgress& b, double wall_h, const BuildProgress& report) {
  // The radius scale is moved by a secant on (scale, porosity): shrinking the spheres loosens the
  // bed, but re-settling gives back about two thirds of it, so the first step assumes a slope
  // of -0.67 (measured on these beds) and later steps use the last two measurements.
  double prev_scale = 0, prev_phi = 0;
  for (int iter = 0; iter < 8; ++iter) {
    const double rmax = *std::max_element(b.sp.r.begin(), b.sp.r.end());
    b.level = spec.level_height_m > 0 ? spec.level_height_m : filled_height(b.sp, spec, rmax);
    if (spec.level_height_m > 0 && filled_height(b.sp, spec, rmax) < spec.level_height_m)
      throw Error("soil bed: level_height_m " + std::to_string(spec.level_height_m) +
                  " m is above what the spheres fill (" + std::to_string(filled_height(b.sp, spec, rmax)) +
                  " m); give more spheres (count) or a lower level");
    const auto box = interior(spec, b.level, rmax);
    b.porosity = porosity_in_box(b.sp.x, b.sp.y, b.sp.z, b.sp.r, box.lo, box.hi);
    if (std::getenv("FURROW_BED_VERBOSE"))
      std::fprintf(stderr, "bed: iteration %d: porosity %.4f at level %.4f m, radius scale %.4f\n", iter, b.porosity,
                   b.level, b.scale);
    if (iter > 0 && std::abs(b.porosity - spec.porosity) < spec.porosity_tolerance) break;
    double slope = -0.67;
    if (iter > 0 && std::abs(b.scale - prev_scale) > 1e-6)
      slope = std::min(-0.1, (b.porosity - prev_phi) / (b.scale - prev_scale));
    const double next = std::clamp(b.scale + (spec.porosity - b.porosity) / slope, 0.8 * b.scale, 1.2 * b.scale);
    prev_scale = b.scale, prev_phi = b.porosity;
    const double s = next / b.scale;
    b.scale = next;
    for (auto& r : b.sp.r) r *= s;
    Stage st = make_world(spec, b.sp, b.band_level, ContactLaw::friction(spec.soil), wall_h, b.dt);
    st.world.set_local_damping(0.7);
    b.steps += settle(st.world, spec, spec.settle_force_ratio, spec.settle_max_steps, b.ratio,
                      [&](double f) { report(0.4 + 0.1 * iter + 0.1 * f, "porosity"); });
    b.sp = take_spheres(st.world);
  }
  if (std::abs(b.porosity - spec.porosity) >= spec.porosity_tolerance)
    throw Error("soil bed: porosity " + std::to_string(b.porosity) + " did not reach the target " +
                std::to_string(spec.porosity) + " within 8 adjustments");
}

// Level: the spheres whose centre is above the level removed, what is left settled once more
// (the layer below loses its overburden) to the criterion before bonding.
void level_off(const BedSpec& spec, BedInProgress& b, double wall_h, const BuildProgress& report) {
  Spheres kept;
  std::vector<std::int32_t> kept_level;
  for (std::size_t i = 0; i < b.sp.x.size(); ++i)
    if (b.sp.z[i] <= b.level) {
      kept.x.push_back(b.sp.x[i]), kept.y.push_back(b.sp.y[i]), kept.z.push_back(b.sp.z[i]), kept.r.push_back(b.sp.r[i]);
      if (!b.band_level.empty()) kept_level.push_back(b.band_level[i]);
    }
  b.sp = std::move(kept);
  b.band_level = std::move(kept_level);
  Stage st = make_world(spec, b.sp, b.band_level, ContactLaw::friction(spec.soil), wall_h, b.dt);
  st.world.set_local_damping(0.7);
  b.steps += settle(st.world, spec, spec.settle_force_ratio, spec.settle_max_steps, b.ratio,
                    [&](double f) { report(0.95 + 0.04 * f, "level"); });
  b.sp = take_spheres(st.world);
}

// The settled bed as kept: its spheres, bonds between the touching pairs (positive overlap),
// and what it measures.
Bed bond_touching_pairs(const BedSpec& spec, const BedInProgress& b) {
  const Spheres& sp = b.sp;
  BedInfo info;
  const double rmax = *std::max_element(sp.r.begin(), sp.r.end());
  const auto box = interior(spec, b.level, rmax);
  info.porosity = porosity_in_box(sp.x, sp.y, sp.z, sp.r, box.lo, box.hi);
  info.surface_height_m = b.level;
  info.radius_min_m = spec.radius_min_m * b.scale;
  info.radius_max_m = spec.radius_min_m * spec.radius_ratio * b.scale;
  info.unbalanced_force_ratio = b.ratio;
  info.settle_steps = b.steps;
  const auto pairs = touching_pairs(sp);
  Bed bed;
  bed.x = sp.x, bed.y = sp.y, bed.z = sp.z, bed.radius = sp.r;
  bed.level = b.band_level;
  double band_d = 0;
  for (std::size_t i = 0; i < b.band_level.size(); ++i)
    if (b.band_level[i] == 1) ++info.band_spheres, band_d += 2 * sp.r[i];
  if (info.band_spheres > 0) info.band_mean_diameter_m = band_d / double(info.band_spheres);
  for (const auto& [i, j] : pairs) {
    bed.bond_i.push_back(i);
    bed.bond_j.push_back(j);
  }
  info.spheres = sp.x.size();
  info.contacts = pairs.size();
  info.bonds = pairs.size();
  bed.info = info;
  return bed;
}

}  // namespace

Bed build_bed(const BedSpec& spec, const std::filesystem::path& cache_dir, int threads, const ProgressFn& progress) {
  const auto file = cache_dir / (spec.hash() + ".h5");
  if (std::filesystem::exists(file)) {
    Bed b = read_bed(file);
    b.info.from_cache = true;
    return b;
  }
  (void)threads;  // the caller sets the OpenMP thread count
  const auto t0 = std::chrono::steady_clock::now();
  const BuildProgress report{progress};
  // Deposition: spheres on a loose lattice above the bin, dropped under gravity with friction
  // off, which packs them more densely than the target; the radii are then scaled down (with
  // the real friction on) until the interior porosity meets the target. Why this way: a frictional
  // pour cannot be made denser afterwards without vibration, but a dense frictionless packing
  // can be loosened exactly by shrinking its spheres, and shrinking keeps the size
  // distribution's shape.
  BedInProgress b;
  b.scale = std::cbrt((1 - 0.36) / (1 - spec.porosity));  // a frictionless pour is about 0.36
  b.dt = spec.time_step_s;
  b.sp = deposit(spec, b.scale, b.band_level);
  const double r_spec_max = spec.radius_min_m * spec.radius_ratio;
  const double lattice_top = *std::max_element(b.sp.z.begin(), b.sp.z.end()) + 2 * r_spec_max * b.scale;
  const double wall_h = std::max(spec.bin_size_m.z, lattice_top);
  pour_without_friction(spec, b, wall_h, lattice_top, report);
  reach_porosity(spec, b, wall_h, report);
  level_off(spec, b, wall_h, report);
  Bed bed = bond_touching_pairs(spec, b);
  bed.info.build_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bed.info.file = file;
  write_bed(file, bed, spec);
  report(1.0, "bed");
  return bed;
}

std::filesystem::path default_bed_cache_dir() {
  if (const char* e = std::getenv("FURROW_BED_CACHE"); e && *e) return e;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "furrow" / "beds";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "furrow" / "beds";
  return std::filesystem::temp_directory_path() / "furrow-beds";
}

}  // namespace furrow::simlink
