#include "furrow/dem/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>

#include "furrow/common/budget.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"

namespace furrow::simlink {

namespace {

Vec3 vec3(const JsonObject& o, std::string_view key) {
  const auto& a = o.get(key);
  if (!a.is_array() || a.size() != 3) o.fail(key, "expected an array of three numbers, got " + a.dump());
  Vec3 v;
  double* out[3] = {&v.x, &v.y, &v.z};
  for (int k = 0; k < 3; ++k) {
    if (!a[k].is_number()) o.fail(key, "expected an array of three numbers, got " + a.dump());
    *out[k] = a[k].get<double>();
    if (!std::isfinite(*out[k])) o.fail(key, "not finite");
  }
  return v;
}
Vec3 vec3_or(const JsonObject& o, std::string_view key, Vec3 fallback) {
  if (!o.has(key)) return fallback;
  if (!o.get(key).is_array()) o.fail(key, "expected an array of three numbers");
  return vec3(o, key);
}
void check_name(const JsonObject& o, std::string_view key, const std::string& name) {
  if (name.empty()) o.fail(key, "must not be empty");
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      o.fail(key, "'" + name + "': use letters, digits, '_', '-' and '.' only");
}

// Uniform double in [0, 1) from 53 random bits: the same on every standard library
// (std::uniform_real_distribution is not specified bit-for-bit).
double unit(std::mt19937_64& g) { return double(g() >> 11) * (1.0 / 9007199254740992.0); }

}  // namespace

std::vector<int> add_soil_bin(World& w, const std::string& name, Vec3 lo, Vec3 hi, int material, bool open_top) {
  const Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  std::vector<int> out;
  auto rect = [&](const std::string& side, Vec3 centre, Vec3 normal, Vec3 u, double hu, double hv) {
    Wall wl;
    wl.name = name + "." + side;
    wl.point = centre;
    wl.normal = normal;
    wl.u = u;
    wl.half_u = hu;
    wl.half_v = hv;
    wl.material = material;
    out.push_back(w.add_wall(wl));
  };
  rect("floor", {c.x, c.y, lo.z}, {0, 0, 1}, {1, 0, 0}, h.x, h.y);
  rect("x_min", {lo.x, c.y, c.z}, {1, 0, 0}, {0, 1, 0}, h.y, h.z);
  rect("x_max", {hi.x, c.y, c.z}, {-1, 0, 0}, {0, 1, 0}, h.y, h.z);
  rect("y_min", {c.x, lo.y, c.z}, {0, 1, 0}, {1, 0, 0}, h.x, h.z);
  rect("y_max", {c.x, hi.y, c.z}, {0, -1, 0}, {1, 0, 0}, h.x, h.z);
  if (!open_top) rect("top", {c.x, c.y, hi.z}, {0, 0, -1}, {1, 0, 0}, h.x, h.y);
  return out;
}

namespace {
// Lattice sites of a block along each axis, as doubles (the product of three ints overflows).
Vec3 block_sites(const BlockSpec& b) {
  const double pitch = 2 * b.radius_max_m * b.spacing_factor;
  return {std::floor((b.hi.x - b.lo.x) / pitch), std::floor((b.hi.y - b.lo.y) / pitch),
          std::floor((b.hi.z - b.lo.z) / pitch)};
}
}  // namespace

std::size_t add_block(World& w, const BlockSpec& b) {
  const double pitch = 2 * b.radius_max_m * b.spacing_factor;
  const Vec3 sites = block_sites(b);
  const double made_max = b.count >= 0 ? std::min(double(b.count), sites.x * sites.y * sites.z) : sites.x * sites.y * sites.z;
  check_allocation("block", "spheres", made_max, kBytesPerSphere);
  const int nx = int(sites.x), ny = int(sites.y), nz = int(sites.z);
  std::mt19937_64 gen(b.seed);
  std::size_t made = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (b.count >= 0 && std::int64_t(made) >= b.count) return made;
        SphereSpec s;
        s.radius = b.radius_min_m + (b.radius_max_m - b.radius_min_m) * unit(gen);
        const double room = std::max(0.0, 0.5 * pitch - s.radius) * b.jitter;
        const double jx = (2 * unit(gen) - 1) * room, jy = (2 * unit(gen) - 1) * room, jz = (2 * unit(gen) - 1) * room;
        s.position = {b.lo.x + pitch * (i + 0.5) + jx, b.lo.y + pitch * (j + 0.5) + jy, b.lo.z + pitch * (k + 0.5) + jz};
        s.velocity = b.velocity;
        s.material = b.material;
        w.add_sphere(s);
        ++made;
      }
  return made;
}

Scene load_scene(const std::filesystem::path& file) {
  const auto j = read_json_file(file);
  return parse_scene(j, file.string(), file.parent_path());
}

namespace {

// The scene file read section by section, each with the world built so far (materials before
// the laws and particles that name them, particles before the bonds between them, everything
// before the time step that depends on it).
struct SceneReader {
  const JsonObject& top;
  Scene& sc;
  World& w;
  const std::string& where;
  const std::filesystem::path& base_dir;
  std::uint64_t seed = 1;
  std::size_t n_explicit = 0;  // particles given one by one (ids 0..n-1), before the blocks'
  double steps = 0;
  std::set<std::string> boundary_names;  // walls and meshes: each name once, results are filed under them

  int material(const JsonObject& o, std::string_view key) const {
    const std::string name = o.string(key);
    const int idx = w.materials().index(name);
    if (idx < 0) o.fail(key, "unknown material '" + name + "'");
    return idx;
  }
  std::pair<int, int> material_pair(const JsonObject& o) const {
    const auto& a = o.get("materials");
    if (!a.is_array() || a.size() != 2 || !a[0].is_string() || !a[1].is_string())
      o.fail("materials", "expected two material names");
    const int m0 = w.materials().index(a[0].get<std::string>()), m1 = w.materials().index(a[1].get<std::string>());
    if (m0 < 0 || m1 < 0) o.fail("materials", "unknown material in " + a.dump());
    return {m0, m1};
  }
  void claim_name(const JsonObject& o, const std::string& name) {
    if (!boundary_names.insert(name).second) o.fail("name", "'" + name + "' is already the name of a wall or mesh");
  }

  void settings();
  void materials();
  void laws();
  void particles();
  void blocks();
  void walls();
  void meshes();
  void bonds();
  void time_step();
  void record();
  void checkpoint();
};

void SceneReader::settings() {
  sc.name = top.string_or("name", std::filesystem::path(where).stem().string());
  seed = std::uint64_t(top.integer_or("seed", 1));
  w.set_gravity(vec3_or(top, "gravity_m_per_s2", {0, 0, -9.81}));
  sc.duration_s = top.positive("duration_s");
  w.set_skin(top.non_negative_or("skin_m", 0));
  w.set_boundary_skin(top.non_negative_or("boundary_skin_m", 0));
  const double alpha = top.non_negative_or("local_damping", 0);
  if (alpha >= 1) top.fail("local_damping", "must be < 1");
  w.set_local_damping(alpha);
  const auto sort_interval = top.integer_in("sort_interval", 20, 0, 1000000);
  w.set_sort_interval(int(sort_interval));
}

void SceneReader::materials() {
  // Materials.
  const auto& mats = top.array("materials");
  if (mats.empty()) top.fail("materials", "at least one material is needed");
  for (std::size_t k = 0; k < mats.size(); ++k) {
    const auto m = top.element("materials", k);
    m.only({"name", "density_kg_per_m3"});
    const std::string name = m.string("name");
    check_name(m, "name", name);
    if (w.materials().index(name) >= 0) m.fail("name", "duplicate material '" + name + "'");
    w.add_material({name, m.positive("density_kg_per_m3")});
  }
}

void SceneReader::laws() {
  if (top.has("contacts")) {
    const auto& cs = top.array("contacts");
    for (std::size_t k = 0; k < cs.size(); ++k) {
      const auto c = top.element("contacts", k);
      const ContactLaw::Params lc = ContactLaw::Params::from_json(c, {"materials"});
      const auto [a, b] = material_pair(c);
      w.set_contact(a, b, lc);
    }
  }
  if (top.has("bond_models")) {
    const auto& bs = top.array("bond_models");
    for (std::size_t k = 0; k < bs.size(); ++k) {
      const auto c = top.element("bond_models", k);
      const ParallelBondModel m = ParallelBondModel::from_json(c, {"materials"});
      const auto [a, b] = material_pair(c);
      w.set_bond_model(a, b, m);
    }
  }
}

void SceneReader::particles() {
  // Particles: the explicit list first (ids 0..n-1 in order), then the blocks.
  if (top.has("particles")) {
    const auto& ps = top.array("particles");
    for (std::size_t k = 0; k < ps.size(); ++k) {
      const auto p = top.element("particles", k);
      p.only({"position_m", "radius_m", "velocity_m_per_s", "angular_velocity_rad_per_s", "material", "fixed"});
      SphereSpec s;
      s.position = vec3(p, "position_m");
      s.radius = p.number("radius_m");
      if (!(s.radius > 0)) p.fail("radius_m", "must be > 0, got " + std::to_string(s.radius));
      s.velocity = vec3_or(p, "velocity_m_per_s", {});
      s.angular_velocity = vec3_or(p, "angular_velocity_rad_per_s", {});
      s.material = p.has("material") ? material(p, "material") : 0;
      s.fixed = p.boolean_or("fixed", false);
      w.add_sphere(s);
    }
    n_explicit = ps.size();
  }
  const double overlap_tol = top.non_negative_or("overlap_tolerance", 0.01);
  {
    // Explicit particles may touch but not overlap by more than overlap_tolerance x the smaller
    // radius: a bigger overlap is almost always a typo and would explode on the first step.
    const auto& P = w.particles();
    std::vector<std::size_t> order(n_explicit);
    for (std::size_t k = 0; k < n_explicit; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return P.x[a] < P.x[b]; });
    double rmax = 0;
    for (std::size_t k = 0; k < n_explicit; ++k) rmax = std::max(rmax, P.radius[k]);
    // Sweep along x: only pairs closer than 2 r_max in x can overlap.
    for (std::size_t a = 0; a < n_explicit; ++a)
      for (std::size_t b = a + 1; b < n_explicit && P.x[order[b]] - P.x[order[a]] < 2 * rmax; ++b) {
        const std::size_t i = std::min(order[a], order[b]), k = std::max(order[a], order[b]);
        const double d = norm(Vec3{P.x[i] - P.x[k], P.y[i] - P.y[k], P.z[i] - P.z[k]});
        const double ov = P.radius[i] + P.radius[k] - d, rs = std::min(P.radius[i], P.radius[k]);
        if (ov > overlap_tol * rs) {
          char buf[160];
          std::snprintf(buf, sizeof buf, "particles[%zu] and particles[%zu] overlap by %.3g m = %.3g x the smaller radius"
                        " (overlap_tolerance is %.3g)", i, k, ov, ov / rs, overlap_tol);
          throw Error(where + ": " + buf);
        }
      }
  }
}

void SceneReader::blocks() {
  if (top.has("blocks")) {
    const auto& bs = top.array("blocks");
    for (std::size_t k = 0; k < bs.size(); ++k) {
      const auto o = top.element("blocks", k);
      o.only({"min_m", "max_m", "radius_min_m", "radius_max_m", "count", "material", "seed", "velocity_m_per_s",
              "spacing_factor", "jitter"});
      BlockSpec b;
      b.lo = vec3(o, "min_m");
      b.hi = vec3(o, "max_m");
      b.radius_min_m = o.positive("radius_min_m");
      b.radius_max_m = o.positive("radius_max_m");
      if (b.radius_max_m < b.radius_min_m) o.fail("radius_max_m", "must be >= radius_min_m");
      if (!(b.hi.x > b.lo.x && b.hi.y > b.lo.y && b.hi.z > b.lo.z)) o.fail("max_m", "must exceed min_m in x, y and z");
      // Absent: fill the block. A count given is how many, so it is at least one.
      b.count = o.has("count") ? o.integer_in("count", -1, 1, INT64_MAX) : -1;
      b.material = o.has("material") ? material(o, "material") : 0;
      b.seed = std::uint64_t(o.integer_or("seed", std::int64_t(seed * 1000003 + k)));
      b.velocity = vec3_or(o, "velocity_m_per_s", {});
      b.spacing_factor = o.number_or("spacing_factor", 1.0);
      if (b.spacing_factor < 1) o.fail("spacing_factor", "must be >= 1 (spheres on the lattice would overlap)");
      b.jitter = o.number_or("jitter", 0.5);
      if (b.jitter < 0 || b.jitter > 1) o.fail("jitter", "must be in [0, 1]");
      {
        const Vec3 sites = block_sites(b);
        const double cells = sites.x * sites.y * sites.z;
        check_allocation(o.where(), "spheres", b.count >= 0 ? std::min(double(b.count), cells) : cells, kBytesPerSphere);
      }
      const std::size_t made = add_block(w, b);
      if (made == 0) o.fail("max_m", "the block is smaller than one lattice cell (2 x radius_max_m x spacing_factor)");
      if (b.count >= 0 && std::int64_t(made) < b.count)
        o.fail("count", "only " + std::to_string(made) + " spheres fit in the block, " + std::to_string(b.count) +
                            " asked");
    }
  }
}

void SceneReader::walls() {
  if (top.has("walls")) {
    const auto& ws = top.array("walls");
    for (std::size_t k = 0; k < ws.size(); ++k) {
      const auto o = top.element("walls", k);
      const std::string type = o.string("type");
      if (type == "plane") {
        o.only({"name", "type", "point_m", "normal", "velocity_m_per_s", "material"});
        Wall wl;
        wl.name = o.string("name");
        check_name(o, "name", wl.name);
        claim_name(o, wl.name);
        wl.point = vec3(o, "point_m");
        wl.normal = vec3(o, "normal");
        if (!(norm(wl.normal) > 0)) o.fail("normal", "must be non-zero");
        wl.velocity = vec3_or(o, "velocity_m_per_s", {});
        wl.material = material(o, "material");
        w.add_wall(wl);
      } else if (type == "rectangle") {
        o.only({"name", "type", "center_m", "normal", "u_axis", "size_m", "velocity_m_per_s", "material"});
        Wall wl;
        wl.name = o.string("name");
        check_name(o, "name", wl.name);
        claim_name(o, wl.name);
        wl.point = vec3(o, "center_m");
        wl.normal = vec3(o, "normal");
        if (!(norm(wl.normal) > 0)) o.fail("normal", "must be non-zero");
        wl.u = vec3(o, "u_axis");
        if (!(norm(cross(wl.u, wl.normal)) > 1e-9 * norm(wl.u) * norm(wl.normal)))
          o.fail("u_axis", "must not be parallel to the normal");
        const auto& sz = o.get("size_m");
        if (!sz.is_array() || sz.size() != 2 || !sz[0].is_number() || !sz[1].is_number() || !(sz[0].get<double>() > 0) ||
            !(sz[1].get<double>() > 0))
          o.fail("size_m", "expected two positive numbers [along u, along v]");
        wl.half_u = 0.5 * sz[0].get<double>();
        wl.half_v = 0.5 * sz[1].get<double>();
        wl.velocity = vec3_or(o, "velocity_m_per_s", {});
        wl.material = material(o, "material");
        w.add_wall(wl);
      } else if (type == "soil_bin") {
        o.only({"name", "type", "min_m", "max_m", "open_top", "material"});
        const std::string name = o.string("name");
        check_name(o, "name", name);
        for (const char* side : {"floor", "x_min", "x_max", "y_min", "y_max", "top"}) claim_name(o, name + "." + side);
        const Vec3 lo = vec3(o, "min_m"), hi = vec3(o, "max_m");
        if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) o.fail("max_m", "must exceed min_m in x, y and z");
        add_soil_bin(w, name, lo, hi, material(o, "material"), o.boolean_or("open_top", true));
      } else {
        o.fail("type", "unknown wall type '" + type + "' (expected plane, rectangle or soil_bin)");
      }
    }
  }
}

void SceneReader::meshes() {
  // Meshes.
  if (top.has("meshes")) {
    const auto& ms = top.array("meshes");
    for (std::size_t k = 0; k < ms.size(); ++k) {
      const auto o = top.element("meshes", k);
      o.only({"name", "stl", "triangles", "scale", "offset_m", "velocity_m_per_s", "reference_point_m", "material"});
      TriangleMesh m;
      m.name = o.string("name");
      check_name(o, "name", m.name);
      claim_name(o, m.name);
      const double scale = o.number_or("scale", 1.0);
      if (!(scale > 0)) o.fail("scale", "must be > 0");
      if (o.has("stl") == o.has("triangles")) o.fail("stl", "give exactly one of 'stl' and 'triangles'");
      if (o.has("stl")) {
        std::filesystem::path p = o.string("stl");
        if (p.is_relative()) p = base_dir / p;
        m.triangles = read_stl(p, scale);
      } else {
        const auto& ts = o.array("triangles");
        for (std::size_t t = 0; t < ts.size(); ++t) {
          const auto& tri = ts[t];
          auto bad = [&] { o.fail("triangles", "element " + std::to_string(t) + ": expected [[x,y,z],[x,y,z],[x,y,z]]"); };
          if (!tri.is_array() || tri.size() != 3) bad();
          Vec3 v[3];
          for (int q = 0; q < 3; ++q) {
            if (!tri[q].is_array() || tri[q].size() != 3) bad();
            for (int c = 0; c < 3; ++c)
              if (!tri[q][c].is_number()) bad();
            v[q] = {tri[q][0].get<double>() * scale, tri[q][1].get<double>() * scale, tri[q][2].get<double>() * scale};
          }
          m.triangles.push_back({v[0], v[1], v[2]});
        }
      }
      if (m.triangles.empty()) o.fail(o.has("stl") ? "stl" : "triangles", "the mesh has no triangles");
      const Vec3 off = vec3_or(o, "offset_m", {});
      for (auto& t : m.triangles) t = {t.a + off, t.b + off, t.c + off};
      m.velocity = vec3_or(o, "velocity_m_per_s", {});
      m.reference_point = vec3_or(o, "reference_point_m", off);
      m.material = material(o, "material");
      w.add_mesh(m);
    }
  }
}

void SceneReader::bonds() {
  // Bonds.
  if (top.has("bonds")) {
    const auto o = top.object("bonds");
    o.only({"pairs", "all_within_gap_m"});
    if (o.has("pairs")) {
      const auto& ps = o.array("pairs");
      for (std::size_t k = 0; k < ps.size(); ++k) {
        const auto& pr = ps[k];
        if (!pr.is_array() || pr.size() != 2 || !pr[0].is_number_integer() || !pr[1].is_number_integer())
          o.fail("pairs", "element " + std::to_string(k) + ": expected [id, id]");
        const auto a = pr[0].get<std::int64_t>(), b = pr[1].get<std::int64_t>();
        if (a < 0 || b < 0 || a >= std::int64_t(w.num_particles()) || b >= std::int64_t(w.num_particles()))
          o.fail("pairs", "element " + std::to_string(k) + ": no particle with id " +
                              std::to_string(a < 0 || a >= std::int64_t(w.num_particles()) ? a : b));
        try {
          w.add_bond(a, b);
        } catch (const Error& e) {
          o.fail("pairs", "element " + std::to_string(k) + ": " + e.what());
        }
      }
    }
    if (o.has("all_within_gap_m")) w.bond_all_within(o.non_negative_or("all_within_gap_m", 0));
  }
}

void SceneReader::time_step() {
  // Time step: given, or a safety factor times the stable limit.
  sc.stable_time_step_s = w.stable_time_step();
  const double safety = top.number_or("time_step_safety", 0.5);
  if (!(safety > 0 && safety <= 1)) top.fail("time_step_safety", "must be in (0, 1]");
  const auto& dtj = top.raw().contains("time_step_s") ? top.get("time_step_s") : nlohmann::json("auto");
  double dt;
  if (dtj.is_string() && dtj.get<std::string>() == "auto") {
    if (!std::isfinite(sc.stable_time_step_s)) top.fail("time_step_s", "'auto' needs at least one contact model and one free particle");
    dt = safety * sc.stable_time_step_s;
  } else {
    dt = top.positive("time_step_s");
    if (dt > sc.stable_time_step_s) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%.4g s is above the stable limit %.4g s (sqrt(m_min/k_max) reduced for damping)",
                    dt, sc.stable_time_step_s);
      if (!top.boolean_or("allow_unstable_time_step", false))
        top.fail("time_step_s", std::string(buf) + "; use a smaller step or set allow_unstable_time_step");
      sc.warnings.push_back(where + ": time_step_s: " + buf);
    }
  }
  w.set_time_step(dt);
  if (sc.duration_s < dt) top.fail("duration_s", "shorter than one time step");
  steps = checked_count(sc.duration_s / dt, kMaxSteps, where + ": duration_s / time_step_s", "time steps");
}

void SceneReader::record() {
  // Recording.
  if (top.has("record")) {
    const auto r = top.object("record");
    r.only({"interval_s", "particles", "boundaries", "bonds", "contacts", "energy", "snapshots"});
    sc.record.interval_s = r.non_negative_or("interval_s", 0);
    sc.record.boundaries = r.boolean_or("boundaries", true);
    sc.record.bonds = r.boolean_or("bonds", true);
    sc.record.contacts = r.boolean_or("contacts", true);
    sc.record.energy = r.boolean_or("energy", false);
    if (r.has("particles")) {
      const auto p = r.object("particles");
      p.only({"ids", "fields"});
      const auto& ids = p.array("ids");
      for (std::size_t k = 0; k < ids.size(); ++k) {
        if (!ids[k].is_number_integer()) p.fail("ids", "element " + std::to_string(k) + " is not an integer");
        const auto id = ids[k].get<std::int64_t>();
        if (id < 0 || id >= std::int64_t(w.num_particles())) p.fail("ids", "no particle with id " + std::to_string(id));
        sc.record.particle_ids.push_back(id);
      }
      const auto& fs = p.array("fields");
      for (std::size_t k = 0; k < fs.size(); ++k) {
        const std::string f = fs[k].is_string() ? fs[k].get<std::string>() : fs[k].dump();
        if (f != "position" && f != "velocity" && f != "angular_velocity" && f != "force" && f != "torque")
          p.fail("fields", "unknown field '" + f + "' (expected position, velocity, angular_velocity, force, torque)");
        sc.record.particle_fields.push_back(f);
      }
    }
    if (r.has("snapshots")) {
      const auto s = r.object("snapshots");
      s.only({"interval_s"});
      sc.record.snapshot_interval_s = s.positive("interval_s");
      checked_count(sc.duration_s / sc.record.snapshot_interval_s, 1e6, r.where() + ".snapshots", "snapshots");
    }
    // The series are held in memory until the end of the run.
    const double records = sc.record.interval_s > 0 ? std::min(steps, sc.duration_s / sc.record.interval_s) + 1 : 101;
    const double per_record =
        8 + 24.0 * double(sc.record.particle_ids.size() * sc.record.particle_fields.size()) +
        (sc.record.boundaries ? 72.0 * double(w.boundaries().num_walls() + w.boundaries().num_meshes()) : 0) + 24 + 16 + 24;
    check_allocation(r.where(), "records", records, per_record);
  }
}

void SceneReader::checkpoint() {
  if (top.has("checkpoint")) {
    const auto c = top.object("checkpoint");
    c.only({"interval_s", "file"});
    sc.checkpoint.interval_s = c.positive("interval_s");
    std::filesystem::path f = c.string("file");
    sc.checkpoint.file = f;
  }
}

}  // namespace

Scene parse_scene(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base_dir) {
  const JsonObject top(j, where);
  top.only({"name", "description", "seed", "gravity_m_per_s2", "time_step_s", "time_step_safety",
            "allow_unstable_time_step", "duration_s", "skin_m", "boundary_skin_m", "local_damping", "sort_interval",
            "overlap_tolerance", "materials", "contacts", "bond_models", "particles", "blocks", "bonds", "walls",
            "meshes", "record", "checkpoint"});
  Scene sc;
  SceneReader r{top, sc, sc.world, where, base_dir};
  r.settings();
  r.materials();
  r.laws();
  r.particles();
  r.blocks();
  if (sc.world.num_particles() == 0) top.fail("particles", "the scene has no particles (give 'particles' or 'blocks')");
  r.walls();
  r.meshes();
  r.bonds();
  r.time_step();
  r.record();
  r.checkpoint();
  return sc;
}

}  // namespace furrow::simlink
