// The furrow side of the LIGGGHTS yardstick (bench/sim/liggghts_pass.sh, bench/sim/LIGGGHTS.md):
// one subsoiler pass set up for LIGGGHTS 3.8 exactly as `furrow sim` sets it up, and the one
// steady-state rule applied to both engines' draft curves.
//
//   furrow_liggghts_scene export --preset FILE --depth-mm D [--speed-mps V] --out DIR [--threads N]
//       DIR/bed.data   the preset's settled bed (built or read from the default cache), as a
//                      LIGGGHTS atom_style granular data file: id type diameter density x y z
//       DIR/tool.stl   the tool as an ASCII STL, placed where the pass places it at t = 0
//       DIR/scene.vars LIGGGHTS `variable` lines: the time step the pass uses, the three contacts
//                      (kn, kt, gamman, gammat, friction), the bin, speed, travel, steps, record
//                      interval, skin and the domain box (in.liggghts_pass includes it)
//   furrow_liggghts_scene steady --csv FILE       a time,draft CSV (header optional)
//   furrow_liggghts_scene steady --result FILE.h5 [--write-csv OUT.csv]   a furrow result file
//       prints one line: STEADY samples=... start_s=... mean_n=... sd_n=... sem_n=...
//       trend_share=... levels_off=... [time_step_s=...] with analysis::mser5, the rule
//       `furrow sim` gives its steady_mean_n by.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/dem/world.hpp"

using namespace furrow;
using namespace furrow::simlink;

namespace {

constexpr double kPi = 3.14159265358979323846;

int usage() {
  std::fprintf(stderr,
               "usage: furrow_liggghts_scene export --preset FILE --depth-mm D [--speed-mps V] --out DIR [--threads N]\n"
               "       furrow_liggghts_scene steady (--csv FILE | --result FILE.h5 [--write-csv OUT.csv])\n");
  return 2;
}

// --key value pairs after the mode.
std::map<std::string, std::string> options(int argc, char** argv) {
  std::map<std::string, std::string> o;
  for (int k = 2; k < argc; ++k) {
    const std::string key = argv[k];
    if (key.rfind("--", 0) != 0 || k + 1 >= argc) throw Error("bad argument '" + key + "' (expected --key value)");
    o[key.substr(2)] = argv[++k];
  }
  return o;
}

std::string need(const std::map<std::string, std::string>& o, const std::string& key) {
  const auto it = o.find(key);
  if (it == o.end()) throw Error("--" + key + " is required");
  return it->second;
}

// LIGGGHTS' hooke/stiffness dashpot is gamma * m_eff (absolute_damping off); furrow's is
// 2 beta sqrt(k m_eff). Equal at the reference effective mass: gamma = 2 beta sqrt(k / m_ref).
double liggghts_gamma(double beta, double k, double m_eff_ref) { return 2.0 * beta * std::sqrt(k / m_eff_ref); }

void write_contact(std::ostream& f, const std::string& tag, const ContactLaw::Params& c, double m_eff_ref) {
  f << "variable kn_" << tag << " equal " << c.contact_normal_stiffness_n_per_m << '\n'
    << "variable kt_" << tag << " equal " << c.contact_shear_stiffness_n_per_m << '\n'
    << "variable gn_" << tag << " equal " << liggghts_gamma(c.damping_ratio_normal, c.contact_normal_stiffness_n_per_m, m_eff_ref)
    << '\n'
    << "variable gt_" << tag << " equal " << liggghts_gamma(c.damping_ratio_shear, c.contact_shear_stiffness_n_per_m, m_eff_ref)
    << '\n'
    << "variable mu_" << tag << " equal " << c.friction << '\n';
}

void write_ascii_stl(const std::filesystem::path& file, const std::vector<Triangle>& tris) {
  std::ofstream f(file);
  if (!f) throw Error("cannot write " + file.string());
  f.precision(12);
  f << "solid tool\n";
  for (const auto& t : tris) {
    Vec3 n = cross(t.b - t.a, t.c - t.a);
    const double len = norm(n);
    if (len > 0) n *= 1.0 / len;
    f << "  facet normal " << n.x << ' ' << n.y << ' ' << n.z << "\n    outer loop\n";
    for (const Vec3& v : {t.a, t.b, t.c}) f << "      vertex " << v.x << ' ' << v.y << ' ' << v.z << '\n';
    f << "    endloop\n  endfacet\n";
  }
  f << "endsolid tool\n";
}

int export_scene(const std::map<std::string, std::string>& o) {
  const SimPreset p = SimPreset::load(need(o, "preset"));
  const double depth_mm = std::stod(need(o, "depth-mm"));
  const double speed = o.count("speed-mps") ? std::stod(o.at("speed-mps")) : 1.0;
  const std::filesystem::path out = need(o, "out");
  if (o.count("threads")) omp_set_num_threads(std::stoi(o.at("threads")));
  if (!(speed > 0)) throw Error("--speed-mps must be > 0");
  if (p.rest_before_bonding_s > 0)
    throw Error("preset '" + p.name + "' rests " + std::to_string(p.rest_before_bonding_s) +
                " s before the tool starts: the LIGGGHTS input has no rest (use a preset without one)");
  std::filesystem::create_directories(out);

  const Bed bed = build_bed(p.bed, default_bed_cache_dir());
  const Vec3 bin = p.bed.bin_size_m;
  // The pass's own scene (subsoiler.hpp): the same spheres (mirrored if the preset says so),
  // the same time step, the tool where build_pass puts it.
  World w;
  add_pass_soil(w, p, bed);
  std::vector<double> x(w.num_particles());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = w.sphere(std::int64_t(i)).position.x;
  const double dt = pass_time_step(p, w, bed);
  const auto steps = std::int64_t(std::ceil(p.travel_m / speed / dt));
  const auto record_every = std::max<std::int64_t>(1, std::llround(p.record_interval_s / dt));
  const double surface = bed.info.surface_height_m;
  PlacedTool placed = place_tool(p, bed, depth_mm);
  std::vector<Triangle>& tris = placed.triangles;
  const Vec3 start = placed.start;
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& t : tris)
    for (const Vec3* v : {&t.a, &t.b, &t.c}) {
      lo = {std::min(lo.x, v->x), std::min(lo.y, v->y), std::min(lo.z, v->z)};
      hi = {std::max(hi.x, v->x), std::max(hi.y, v->y), std::max(hi.z, v->z)};
    }
  write_ascii_stl(out / "tool.stl", tris);

  // The domain holds the bin, the bed and the tool over its whole travel (LIGGGHTS stops when a
  // mesh leaves it); margins of 5 cm. The spheres never reach the top: the box is fixed.
  double rmax = 0, rsum = 0;
  for (double r : bed.radius) rmax = std::max(rmax, r), rsum += r;
  const double rmean = rsum / double(bed.radius.size());
  const double margin = 0.05;
  const double dxlo = std::min(0.0, lo.x) - margin, dxhi = std::max(bin.x, hi.x + p.travel_m) + margin;
  const double dylo = std::min(0.0, lo.y) - margin, dyhi = std::max(bin.y, hi.y) + margin;
  const double dzlo = -margin, dzhi = std::max({bin.z, surface + 0.01, hi.z}) + margin;

  {
    std::ofstream f(out / "bed.data");
    if (!f) throw Error("cannot write " + (out / "bed.data").string());
    f.precision(17);
    f << "furrow bed " << bed.info.file.filename().string() << " (preset " << p.name << "), atom_style granular\n\n"
      << x.size() << " atoms\n3 atom types\n\n"
      << dxlo << ' ' << dxhi << " xlo xhi\n"
      << dylo << ' ' << dyhi << " ylo yhi\n"
      << dzlo << ' ' << dzhi << " zlo zhi\n\nAtoms\n\n";
    for (std::size_t i = 0; i < x.size(); ++i)
      f << i + 1 << " 1 " << 2 * bed.radius[i] << ' ' << p.bed.density_kg_per_m3 << ' ' << x[i] << ' ' << bed.y[i] << ' '
        << bed.z[i] << '\n';
  }

  // The reference pair for the damping: two spheres of the bed's mean radius (m_eff = m / 2);
  // a wall or the tool against one such sphere (m_eff = m: the boundary's mass is infinite).
  const double m_ref = p.bed.density_kg_per_m3 * 4.0 / 3.0 * kPi * rmean * rmean * rmean;
  {
    std::ofstream f(out / "scene.vars");
    if (!f) throw Error("cannot write " + (out / "scene.vars").string());
    f.precision(17);
    f << "# furrow_liggghts_scene export: preset " << p.name << ", depth " << depth_mm << " mm, speed " << speed
      << " m/s, bed " << bed.info.file.string() << "\n"
      << "# " << x.size() << " spheres, radii " << bed.info.radius_min_m << " .. " << rmax << " m (mean " << rmean
      << "), surface " << surface << " m, porosity " << bed.info.porosity << "\n"
      << "# damping: gamma = 2 beta sqrt(k / m_eff_ref), m_ref = " << m_ref << " kg (mean-radius sphere);"
      << " soil-soil m_eff = m_ref / 2, soil-wall and soil-tool m_eff = m_ref\n"
      << "# tool working point at t = 0: " << start.x << ' ' << start.y << ' ' << start.z << "; tool box " << lo.x << ' ' << lo.y
      << ' ' << lo.z << " .. " << hi.x << ' ' << hi.y << ' ' << hi.z << "\n";
    f << "variable dt equal " << dt << '\n'
      << "variable steps equal " << steps << '\n'
      << "variable record_every equal " << record_every << '\n'
      << "variable record_interval equal " << double(record_every) * dt << '\n'
      << "variable speed equal " << speed << '\n'
      << "variable travel equal " << p.travel_m << '\n'
      << "variable lx equal " << bin.x << '\n'
      << "variable ly equal " << bin.y << '\n'
      << "variable lz equal " << bin.z << '\n'
      << "variable surface equal " << surface << '\n'
      << "variable depth equal " << depth_mm / 1000.0 << '\n'
      << "variable skin equal " << (p.skin_m > 0 ? p.skin_m : 0.2 * bed.info.radius_min_m) << '\n'
      << "variable density equal " << p.bed.density_kg_per_m3 << '\n'
      << "variable m_ref equal " << m_ref << '\n'
      << "variable tool_x0 equal " << start.x << '\n'
      << "variable tool_y0 equal " << start.y << '\n'
      << "variable tool_z0 equal " << start.z << '\n';
    write_contact(f, "ss", p.bed.soil, 0.5 * m_ref);
    write_contact(f, "sw", p.bed.wall, m_ref);
    write_contact(f, "st", p.tool_contact, m_ref);
  }
  std::printf("EXPORT spheres=%zu dt=%.9g steps=%lld record_every=%lld surface_m=%.6f tool_x0=%.6f tool_z0=%.6f "
              "rmean=%.6g m_ref=%.6g bed=%s from_cache=%d -> %s\n",
              x.size(), dt, static_cast<long long>(steps), static_cast<long long>(record_every), surface, start.x, start.z,
              rmean, m_ref, bed.info.file.c_str(), int(bed.info.from_cache), out.c_str());
  return 0;
}

// A time,draft CSV: one pair a line, a header (any line not starting with a number) skipped.
void read_csv(const std::filesystem::path& file, std::vector<double>& t, std::vector<double>& d) {
  std::ifstream f(file);
  if (!f) throw Error("cannot read " + file.string());
  std::string line;
  while (std::getline(f, line)) {
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    std::istringstream s(line);
    double a = 0, b = 0;
    if (s >> a >> b) t.push_back(a), d.push_back(b);
  }
  if (d.empty()) throw Error(file.string() + ": no time,draft rows");
}

int steady(const std::map<std::string, std::string>& o) {
  std::vector<double> t, d;
  double dt = 0;
  if (o.count("csv")) {
    read_csv(o.at("csv"), t, d);
  } else {
    const PassResult r = read_draft_curve(need(o, "result"));
    t = r.time_s;
    d = r.draft_n;
    dt = r.time_step_s;
    if (o.count("write-csv")) {
      std::ofstream f(o.at("write-csv"));
      f.precision(10);
      f << "time_s,draft_n\n";
      for (std::size_t k = 0; k < t.size(); ++k) f << t[k] << ',' << d[k] << '\n';
    }
  }
  // The rule of `furrow sim` (subsoiler_sim.cpp, summarise): MSER-5 over the whole curve, its
  // window's mean, and the batch-means standard error over that window.
  const auto st = analysis::mser5(d);
  const double sem = analysis::batch_means_sem(d, st.start_index);
  std::printf("STEADY samples=%zu start_s=%.6g mean_n=%.6g sd_n=%.6g sem_n=%.6g trend_share=%.4f levels_off=%d", d.size(),
              t[st.start_index], st.mean, st.stddev, sem, st.trend_share, int(st.levels_off()));
  if (dt > 0) std::printf(" time_step_s=%.9g", dt);
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string mode = argv[1];
  try {
    const auto o = options(argc, argv);
    if (mode == "export") return export_scene(o);
    if (mode == "steady") return steady(o);
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "furrow_liggghts_scene: %s\n", e.what());
    return 1;
  }
}
