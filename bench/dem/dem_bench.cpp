// DEM throughput benchmark: spheres (radii uniform 6-18 mm, 2760 kg/m^3, kn 4e5, ks 3.5e5 N/m,
// friction 0.93) dropped into a 1 x 0.5 m bin (the footprint scales with N so the bed depth stays
// the same), settled under gravity with dt = 1e-5 s; then particle-steps per second are measured
// over a window, unbonded and (optionally) bonded, for each thread count asked.
//
//   furrow_dem_bench --n 40000 --settle-steps 30000 --steps 2000 --threads 1,2 [--bonded]
//                    [--save-bed bed.h5] [--load-bed bed.h5 [--bed-tiles 2 | --bed-crop 2]]
//                    [--liggghts-data bed.data] [--rebuild-every K]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "furrow/dem/scene.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"

using namespace furrow::simlink;

namespace {

struct Args {
  long n = 40000;
  long settle_steps = 30000;
  long steps = 2000;
  std::vector<int> threads{1, 2};
  bool bonded = false;
  bool unbonded = true;
  std::string save_bed, load_bed, liggghts_data;
  double skin = 0;
  int tiles = 1, crop = 1;
  long rebuild_every = 0;  // > 0: force a neighbour-list rebuild every this many steps
};

struct Bin {
  double lx, ly, lz;
};
Bin bin_for(long n) {
  // 40 000 spheres -> 1 x 0.5 m; the footprint grows with N so the depth stays the same.
  const double area = 0.5 * double(n) / 40000.0;
  const double lx = std::sqrt(2 * area);
  // The lattice (pitch 36 mm) needs this height; the bin walls are at least 1 m high.
  const long per_layer = long(lx / 0.036) * long(0.5 * lx / 0.036);
  const double h = 0.036 * double((n + per_layer - 1) / per_layer) + 0.04;
  return {lx, 0.5 * lx, std::max(1.0, h)};
}

// A settled bed saved by --save-bed (a checkpoint), imported as plain spheres (contact history
// is not needed to time the stepping). --bed-tiles 2 lays 2 x 2 copies side by side (4 N spheres
// on a 4x footprint); --bed-crop 2 keeps the quarter x < Lx/2, y < Ly/2 (N/4 spheres).
std::vector<SphereSpec> bed;
Bin bed_bin{0, 0, 0};

void load_bed(const Args& a, int tiles, int crop) {
  furrow::h5::File f(a.load_bed, furrow::h5::File::Mode::read_only);
  const auto g = f.root().open_group("checkpoint").open_group("particles");
  const auto id = g.read_int64("id");
  const auto x = g.read_doubles("x"), y = g.read_doubles("y"), z = g.read_doubles("z");
  const auto vx = g.read_doubles("vx"), vy = g.read_doubles("vy"), vz = g.read_doubles("vz");
  const auto wx = g.read_doubles("wx"), wy = g.read_doubles("wy"), wz = g.read_doubles("wz");
  const auto r = g.read_doubles("radius");
  const Bin b0 = bin_for(long(id.size()));
  std::vector<std::size_t> order(id.size());
  for (std::size_t i = 0; i < id.size(); ++i) order[id[i]] = i;  // by id: independent of the sort
  for (int tx = 0; tx < tiles; ++tx)
    for (int ty = 0; ty < tiles; ++ty)
      for (std::size_t k : order) {
        if (crop > 1 && (x[k] > b0.lx / crop || y[k] > b0.ly / crop)) continue;
        SphereSpec s;
        s.position = {x[k] + tx * b0.lx, y[k] + ty * b0.ly, z[k]};
        s.velocity = {vx[k], vy[k], vz[k]};
        s.angular_velocity = {wx[k], wy[k], wz[k]};
        s.radius = r[k];
        bed.push_back(s);
      }
  bed_bin = {b0.lx * tiles / crop, b0.ly * tiles / crop, b0.lz};
}

World make_world(const Args& a) {
  World w;
  const int soil = w.add_material({"soil", 2760});
  const int steel = w.add_material({"steel", 7850});
  ContactLaw::Params c;
  c.contact_normal_stiffness_n_per_m = 4e5;
  c.contact_shear_stiffness_n_per_m = 3.5e5;
  c.friction = 0.93;
  c.damping_ratio_normal = 0.8;
  c.damping_ratio_shear = 0.6;
  w.set_contact(soil, soil, c);
  w.set_contact(soil, steel, c);
  ParallelBondModel b;  // the paper's Table 1
  b.radius_multiplier = 1.0;
  b.normal_stiffness_pa_per_m = 1e6;
  b.shear_stiffness_pa_per_m = 1e6;
  b.normal_strength_pa = 1e6;
  b.shear_strength_pa = 1e6;
  w.set_bond_model(soil, soil, b);
  w.set_gravity({0, 0, -9.81});
  w.set_time_step(1e-5);
  if (a.skin > 0) w.set_skin(a.skin);
  const Bin bin = a.load_bed.empty() ? bin_for(a.n) : bed_bin;
  add_soil_bin(w, "bin", {0, 0, 0}, {bin.lx, bin.ly, bin.lz}, steel, true);
  if (a.load_bed.empty()) {
    BlockSpec blk;
    blk.lo = {0, 0, 0};
    blk.hi = {bin.lx, bin.ly, bin.lz};
    blk.radius_min_m = 0.006;
    blk.radius_max_m = 0.018;
    blk.count = a.n;
    blk.material = soil;
    blk.seed = 2014;
    add_block(w, blk);
  } else {
    for (const auto& s : bed) w.add_sphere(s);
  }
  return w;
}

double measure(World& w, long steps) {
  w.step(10);  // set-up (first list build, sort) and warm caches, not timed
  const auto t0 = std::chrono::steady_clock::now();
  w.step(steps);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return double(steps) * double(w.num_particles()) / s;
}

void write_liggghts_data(const World& w, const Bin& bin, const std::string& path) {
  // LAMMPS/LIGGGHTS atom_style sphere: id type diameter density x y z
  const auto& p = w.particles();
  std::ofstream f(path);
  f.precision(17);
  f << "furrow settled bed\n\n" << p.size() << " atoms\n2 atom types\n\n";
  f << "-0.05 " << bin.lx + 0.05 << " xlo xhi\n-0.05 " << bin.ly + 0.05 << " ylo yhi\n-0.05 " << bin.lz + 0.5
    << " zlo zhi\n\nAtoms\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    f << p.id[i] + 1 << " 1 " << 2 * p.radius[i] << " 2760 " << p.x[i] << ' ' << p.y[i] << ' ' << p.z[i] << '\n';
  f << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    f << p.id[i] + 1 << ' ' << p.vx[i] << ' ' << p.vy[i] << ' ' << p.vz[i] << ' ' << p.wx[i] << ' ' << p.wy[i] << ' '
      << p.wz[i] << '\n';
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  for (const char* p = s; *p;) {
    out.push_back(std::atoi(p));
    while (*p && *p != ',') ++p;
    if (*p == ',') ++p;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", k.c_str()); std::exit(2); }
      return argv[++i];
    };
    if (k == "--n") a.n = std::atol(next());
    else if (k == "--settle-steps") a.settle_steps = std::atol(next());
    else if (k == "--steps") a.steps = std::atol(next());
    else if (k == "--threads") a.threads = parse_list(next());
    else if (k == "--bonded") a.bonded = true;
    else if (k == "--bonded-only") { a.bonded = true; a.unbonded = false; }
    else if (k == "--save-bed") a.save_bed = next();
    else if (k == "--load-bed") a.load_bed = next();
    else if (k == "--liggghts-data") a.liggghts_data = next();
    else if (k == "--skin") a.skin = std::atof(next());
    else if (k == "--bed-tiles") a.tiles = std::atoi(next());
    else if (k == "--bed-crop") a.crop = std::atoi(next());
    else if (k == "--rebuild-every") a.rebuild_every = std::atol(next());
    else { std::fprintf(stderr, "unknown option %s\n", k.c_str()); return 2; }
  }
  if (!a.load_bed.empty()) load_bed(a, std::max(1, a.tiles), std::max(1, a.crop));
  World w = make_world(a);
  const Bin bin = a.load_bed.empty() ? bin_for(a.n) : bed_bin;
  if (a.rebuild_every > 0) {
    // A wall far above the bed, moving away from it: it touches nothing, but a moving boundary
    // may close the skin, so the lists are rebuilt whenever it has moved the skin, as a tool
    // driven through a bed and the soil it throws make them (in the quick preset's pass at
    // 220 mm, every 16 steps with the default skin and every 41 with the preset's 3 mm).
    double r_min = 1e300;
    for (double r : w.particles().radius) r_min = std::min(r_min, r);
    const double skin = a.skin > 0 ? a.skin : 0.2 * r_min;
    Wall far;
    far.name = "far";
    far.point = {0, 0, bin.lz + 1.0};
    far.normal = {0, 0, -1};
    far.velocity = {0, 0, skin / ((double(a.rebuild_every) - 0.5) * w.time_step())};
    far.material = w.materials().index("steel");
    w.add_wall(far);
  }
  std::printf("particles %zu, bin %.3f x %.3f x %.3f m, dt %.3g s, stable limit %.3g s\n", w.num_particles(),
              bin.lx, bin.ly, bin.lz, w.time_step(), w.stable_time_step());
  std::printf("bond kernel %s\n", BondSet::kernel());
  std::printf("BIN lx=%.17g ly=%.17g lz=%.17g skin=%.17g\n", bin.lx, bin.ly, bin.lz, 0.2 * 0.006);
  if (a.settle_steps > 0) {
    omp_set_num_threads(a.threads.empty() ? 2 : *std::max_element(a.threads.begin(), a.threads.end()));
    const auto t0 = std::chrono::steady_clock::now();
    for (long done = 0; done < a.settle_steps;) {
      const long chunk = std::min(a.settle_steps - done, 5000L);
      w.step(chunk);
      done += chunk;
      std::printf("settle: %ld steps, t = %.3f s, KE = %.4g J, contacts %zu, rebuilds %zu, %.1f s wall\n", done,
                  w.time(), kinetic_energy(w), w.contacts().spheres, w.neighbours().builds(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      std::fflush(stdout);
    }
  }
  if (!a.save_bed.empty()) {
    furrow::h5::File f(a.save_bed, furrow::h5::File::Mode::create_truncate);
    w.save_checkpoint(f.root().create_group("checkpoint"));
  }
  if (!a.liggghts_data.empty()) write_liggghts_data(w, bin, a.liggghts_data);
  w.step(0);  // lists and forces of the bed as it is, so the contact count below is real
  double zmax = 0;
  for (double z : w.particles().z) zmax = std::max(zmax, z);
  std::printf("bed: KE = %.4g J, contacts %zu (%.2f per sphere), top z = %.3f m\n", kinetic_energy(w),
              w.contacts().spheres, 2.0 * double(w.contacts().spheres) / double(w.num_particles()), zmax);
  if (a.steps <= 0) return 0;
  for (int t : a.threads) {
    omp_set_num_threads(t);
    if (a.unbonded) {
      World u = w;  // same state for every thread count
      const double rate = measure(u, a.steps);
      std::printf("RESULT n=%zu bonded=0 threads=%d steps=%ld particle_steps_per_s=%.4g rebuilds=%zu\n",
                  u.num_particles(), t, a.steps, rate, u.neighbours().builds());
    }
    if (a.bonded) {
      World b = w;
      const auto made = b.bond_all_within(0.0005);
      const double rate = measure(b, a.steps);
      std::printf("RESULT n=%zu bonded=1 bonds=%zu threads=%d steps=%ld particle_steps_per_s=%.4g broken=%zu rebuilds=%zu\n",
                  b.num_particles(), made, t, a.steps, rate,
                  b.bonds().counts().broken_tensile + b.bonds().counts().broken_shear, b.neighbours().builds());
    }
    std::fflush(stdout);
  }
  return 0;
}
