// The boundaries: walls and meshes as set up, their moves, the candidate entries of each
// neighbour build (with the histories carried over), the loads' totals, and their part of the
// checkpoint. The contacts themselves are in boundary_contacts.hpp (the force pass's).
#include "furrow/dem/boundaries.hpp"

#include "checkpoint_io.hpp"
#include "furrow/common/error.hpp"
#include "furrow/dem/materials.hpp"
#include "furrow/h5/h5.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

int Boundaries::add_wall(const Wall& w, int materials) {
  Wall c = w;
  const double l = norm(c.normal);
  if (!(l > 0)) throw Error("wall '" + w.name + "': normal must be non-zero");
  c.normal *= 1.0 / l;
  if (!c.is_plane()) {
    // Make u, v an orthonormal pair in the plane.
    c.u -= dot(c.u, c.normal) * c.normal;
    if (!(norm(c.u) > 0)) throw Error("wall '" + w.name + "': u axis must not be parallel to the normal");
    c.u *= 1.0 / norm(c.u);
    c.v = cross(c.normal, c.u);
  }
  if (c.material < 0 || c.material >= materials) throw Error("wall '" + w.name + "': bad material");
  walls.walls.push_back(c);
  walls.offset.push_back({});
  walls.offset_ref.push_back({});
  walls.load.push_back({});
  return int(walls.walls.size()) - 1;
}

int Boundaries::add_mesh(const TriangleMesh& m, int materials) {
  if (m.material < 0 || m.material >= materials) throw Error("mesh '" + m.name + "': bad material");
  const int k = int(meshes.meshes.size());
  meshes.meshes.push_back(m);
  for (const auto& t : m.triangles) {
    meshes.tris.push_back(t);
    meshes.tri_mesh.push_back(k);
    const Vec3 nn = cross(t.b - t.a, t.c - t.a);
    const double l = norm(nn);
    meshes.tri_normal.push_back(l > 0 ? (1.0 / l) * nn : Vec3{0, 0, 1});
  }
  meshes.offset.push_back({});
  meshes.offset_ref.push_back({});
  meshes.load.push_back({});
  return k;
}

void Boundaries::drift(double dt) {
  for (std::size_t w = 0; w < walls.walls.size(); ++w) walls.offset[w] += dt * walls.walls[w].velocity;
  for (std::size_t k = 0; k < meshes.meshes.size(); ++k) meshes.offset[k] += dt * meshes.meshes[k].velocity;
}

double Boundaries::displacement() const {
  double m = 0;
  for (std::size_t w = 0; w < walls.walls.size(); ++w) m = std::max(m, norm(walls.offset[w] - walls.offset_ref[w]));
  for (std::size_t k = 0; k < meshes.meshes.size(); ++k)
    m = std::max(m, norm(meshes.offset[k] - meshes.offset_ref[k]));
  return m;
}

void Boundaries::mark_reference() {
  walls.offset_ref = walls.offset;
  meshes.offset_ref = meshes.offset;
}

void Boundaries::clear_entries() {
  walls.start.clear();
  meshes.start.clear();
}

bool Boundaries::any_moving() const {
  bool moves = false;
  for (const Wall& w : walls.walls) moves = moves || norm2(w.velocity) > 0;
  for (const TriangleMesh& m : meshes.meshes) moves = moves || norm2(m.velocity) > 0;
  return moves;
}

bool Boundaries::touches_moving(std::size_t i) const {
  for (std::int32_t e = walls.start[i]; e < walls.start[i + 1]; ++e)
    if (norm2(walls.walls[std::size_t(walls.index[e])].velocity) > 0) return true;
  for (std::int32_t e = meshes.start[i]; e < meshes.start[i + 1]; ++e)
    if (norm2(meshes.meshes[std::size_t(meshes.mesh[e])].velocity) > 0) return true;
  return false;
}

void WallSet::build_entries(const std::vector<double>& xr, const std::vector<double>& yr, const std::vector<double>& zr,
                            const std::vector<double>& radius, double skin, const std::vector<std::int64_t>& perm_old) {
  // Entries for the particles within radius + boundary skin of a wall.
  const std::size_t n = xr.size();
  std::vector<std::int32_t> o_start, o_idx;
  std::vector<ContactLaw::History> o_history;
  o_start.swap(start);
  o_idx.swap(index);
  o_history.swap(history);
  const bool have = o_start.size() == n + 1;
  std::vector<std::int32_t> wc(n, 0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{xr[i], yr[i], zr[i]};
    WallTouch t;
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (touch_wall(walls[w], offset[w], p, radius[i] + skin, t)) ++wc[i];
  }
  start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) start[i + 1] = start[i] + wc[i];
  index.resize(start[n]);
  history.assign(index.size(), ContactLaw::History{});
  out.assign(index.size(), BoundaryLoad{});
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{xr[i], yr[i], zr[i]};
    WallTouch t;
    std::int32_t e = start[i];
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (touch_wall(walls[w], offset[w], p, radius[i] + skin, t)) {
        index[e] = std::int32_t(w);
        if (have) {
          const auto oi = perm_old[i];
          for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
            if (o_idx[q] == std::int32_t(w)) history[e] = o_history[q];
        }
        ++e;
      }
  }
}

void MeshSet::build_entries(const CellGrid& g, const std::vector<double>& xr, const std::vector<double>& yr,
                            const std::vector<double>& zr, const std::vector<double>& radius, double rmax, double skin,
                            const std::vector<std::int64_t>& perm_old) {
  // (particle, triangle) candidates from the cells each triangle's box covers.
  const std::size_t n = xr.size();
  std::vector<std::int32_t> o_start, o_mesh;
  std::vector<Slot> o_slots;
  o_start.swap(start);
  o_mesh.swap(mesh);
  o_slots.swap(slots);
  std::vector<std::pair<std::int32_t, std::int32_t>> cand;  // (particle, triangle)
  const double reach = rmax + skin;
  const double gx = g.lo.x + g.nx * g.h, gy = g.lo.y + g.ny * g.h, gz = g.lo.z + g.nz * g.h;
  for (std::size_t t = 0; t < tris.size() && n > 0; ++t) {
    const Vec3 off = offset[tri_mesh[t]];
    const Triangle tr{tris[t].a + off, tris[t].b + off, tris[t].c + off};
    const Vec3 lo{std::min({tr.a.x, tr.b.x, tr.c.x}) - reach, std::min({tr.a.y, tr.b.y, tr.c.y}) - reach,
                  std::min({tr.a.z, tr.b.z, tr.c.z}) - reach};
    const Vec3 hi{std::max({tr.a.x, tr.b.x, tr.c.x}) + reach, std::max({tr.a.y, tr.b.y, tr.c.y}) + reach,
                  std::max({tr.a.z, tr.b.z, tr.c.z}) + reach};
    if (hi.x < g.lo.x || hi.y < g.lo.y || hi.z < g.lo.z || lo.x > gx || lo.y > gy || lo.z > gz) continue;
    const int x0 = g.coord(lo.x, g.lo.x, g.nx), x1 = g.coord(hi.x, g.lo.x, g.nx);
    const int y0 = g.coord(lo.y, g.lo.y, g.ny), y1 = g.coord(hi.y, g.lo.y, g.ny);
    const int z0 = g.coord(lo.z, g.lo.z, g.nz), z1 = g.coord(hi.z, g.lo.z, g.nz);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const std::size_t c = g.cell(x, y, z);
          for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
            const std::int32_t i = g.list[k];
            const Vec3 p{xr[i], yr[i], zr[i]};
            Feature f;
            const Vec3 q = closest_point_on_triangle(tr, p, f);
            const double cut = radius[i] + skin;
            if (norm2(p - q) < cut * cut) cand.push_back({i, std::int32_t(t)});
          }
        }
  }
  group(cand, n);
  if (o_start.size() != n + 1) return;
  // Carry each (particle, mesh) entry's slots over.
  for (std::size_t i = 0; i < n; ++i) {
    const auto oi = perm_old[i];
    for (std::int32_t e = start[i]; e < start[i + 1]; ++e)
      for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
        if (o_mesh[q] == mesh[e])
          std::copy(o_slots.begin() + q * kSlots, o_slots.begin() + (q + 1) * kSlots, slots.begin() + e * kSlots);
  }
}

void MeshSet::group(const std::vector<std::pair<std::int32_t, std::int32_t>>& cand, std::size_t n) {
  // Group by particle, keeping triangle order (so mesh order) within a particle; one entry per
  // (particle, mesh) with its range of candidate triangles.
  std::vector<std::int32_t> cs(n + 1, 0);
  for (auto& c : cand) ++cs[c.first + 1];
  for (std::size_t i = 0; i < n; ++i) cs[i + 1] += cs[i];
  candidates.resize(cand.size());
  {
    std::vector<std::int32_t> fill(cs.begin(), cs.end() - 1);
    for (auto& c : cand) candidates[fill[c.first]++] = c.second;
    for (std::size_t i = 0; i < n; ++i) std::sort(candidates.begin() + cs[i], candidates.begin() + cs[i + 1]);
  }
  start.assign(n + 1, 0);
  mesh.clear();
  tri_begin.clear();
  tri_end.clear();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t k = cs[i]; k < cs[i + 1]; ++k) {
      const std::int32_t m = tri_mesh[candidates[k]];
      if (k == cs[i] || m != mesh.back()) {
        mesh.push_back(m);
        tri_begin.push_back(k);
        tri_end.push_back(k);
      }
      tri_end.back() = k + 1;
    }
    start[i + 1] = std::int32_t(mesh.size());
  }
  slots.assign(mesh.size() * kSlots, Slot{});
  out.assign(mesh.size(), BoundaryLoad{});
}

void Boundaries::sum_loads() {
  for (auto& l : walls.load) l = {};
  for (std::size_t e = 0; e < walls.index.size(); ++e) {
    walls.load[walls.index[e]].force += walls.out[e].force;
    walls.load[walls.index[e]].moment += walls.out[e].moment;
  }
  for (auto& l : meshes.load) l = {};
  for (std::size_t e = 0; e < meshes.mesh.size(); ++e) {
    meshes.load[meshes.mesh[e]].force += meshes.out[e].force;
    meshes.load[meshes.mesh[e]].moment += meshes.out[e].moment;
  }
}

void Boundaries::add_wall_energy(std::size_t i, const Particles& p, const MaterialTable& m, double& e) const {
  if (walls.start.size() != p.size() + 1) return;  // not built yet (nothing stepped)
  const int ts = m.size();
  const Vec3 xi{p.x[i], p.y[i], p.z[i]};
  for (std::int32_t q = walls.start[i]; q < walls.start[i + 1]; ++q) {
    const Wall& w = walls.walls[walls.index[q]];
    const int pair = p.material[i] * ts + w.material;
    if (!m.has_contact(pair)) continue;
    const auto& c = m.contact_at(pair);
    WallTouch t;
    if (touch_wall(w, walls.offset[walls.index[q]], xi, p.radius[i], t))
      e += ContactLaw::normal_energy(c, p.radius[i] - t.distance);
    e += ContactLaw::history_energy(c, walls.history[q]);
  }
}

namespace {

// A mesh slot in the checkpoint: its normal, then the law's history, as doubles.
constexpr std::size_t kHistoryDoubles = sizeof(ContactLaw::History) / sizeof(double);
constexpr std::size_t kSlotDoubles = 3 + kHistoryDoubles;

}  // namespace

void Boundaries::save(const h5::Group& root) const {
  static_assert(sizeof(BoundaryLoad) == 6 * sizeof(double));
  static_assert(sizeof(ContactLaw::History) % sizeof(double) == 0 &&
                std::is_trivially_copyable_v<ContactLaw::History>);
  using checkpoint_io::flat;
  root.set_attr("walls", std::int64_t(walls.walls.size()));
  root.set_attr("meshes", std::int64_t(meshes.meshes.size()));
  root.set_attr("triangles", std::int64_t(meshes.tris.size()));
  const auto W = root.create_group("walls");
  W.write("offset", flat(walls.offset));
  W.write("offset_ref", flat(walls.offset_ref));
  W.write("load", flat(walls.load));
  W.write("start", walls.start);
  W.write("index", walls.index);
  W.write("shear", flat(walls.history));

  const auto M = root.create_group("meshes");
  M.write("offset", flat(meshes.offset));
  M.write("offset_ref", flat(meshes.offset_ref));
  M.write("load", flat(meshes.load));
  M.write("start", meshes.start);
  M.write("mesh", meshes.mesh);
  M.write("tri_begin", meshes.tri_begin);
  M.write("tri_end", meshes.tri_end);
  M.write("candidates", meshes.candidates);
  std::vector<double> slots(meshes.slots.size() * kSlotDoubles);
  std::vector<std::uint8_t> used;
  for (std::size_t k = 0; k < meshes.slots.size(); ++k) {
    const MeshSet::Slot& s = meshes.slots[k];
    double* at = slots.data() + k * kSlotDoubles;
    at[0] = s.normal.x;
    at[1] = s.normal.y;
    at[2] = s.normal.z;
    std::memcpy(at + 3, &s.shear, sizeof(ContactLaw::History));
    used.push_back(s.used);
  }
  M.write("slots", slots);
  M.write("slot_used", used);
}

void Boundaries::load(const h5::Group& root) {
  using checkpoint_io::unflat;
  const auto where = root.where();
  const auto W = root.open_group("walls");
  walls.offset = unflat<Vec3>(W.read_doubles("offset"), "walls/offset");
  walls.offset_ref = unflat<Vec3>(W.read_doubles("offset_ref"), "walls/offset_ref");
  walls.load = unflat<BoundaryLoad>(W.read_doubles("load"), "walls/load");
  walls.start = W.read_int32("start");
  walls.index = W.read_int32("index");
  walls.history = checkpoint_io::unflat_history<ContactLaw::History>(W.read_doubles("shear"), walls.index.size(), "walls/shear");
  walls.out.assign(walls.index.size(), BoundaryLoad{});

  const auto M = root.open_group("meshes");
  meshes.offset = unflat<Vec3>(M.read_doubles("offset"), "meshes/offset");
  meshes.offset_ref = unflat<Vec3>(M.read_doubles("offset_ref"), "meshes/offset_ref");
  meshes.load = unflat<BoundaryLoad>(M.read_doubles("load"), "meshes/load");
  meshes.start = M.read_int32("start");
  meshes.mesh = M.read_int32("mesh");
  meshes.tri_begin = M.read_int32("tri_begin");
  meshes.tri_end = M.read_int32("tri_end");
  meshes.candidates = M.read_int32("candidates");
  const auto slots = M.read_doubles("slots");
  const auto used = M.read_uint8("slot_used");
  // A checkpoint from when the history was the shear spring alone has slots of six doubles.
  const std::size_t width = used.empty() ? kSlotDoubles : slots.size() / used.size();
  if ((width != kSlotDoubles && width != 6) || slots.size() != used.size() * width ||
      used.size() != meshes.mesh.size() * MeshSet::kSlots)
    throw Error(where + "/meshes: inconsistent slot sizes");
  meshes.slots.resize(used.size());
  for (std::size_t k = 0; k < used.size(); ++k) {
    const double* at = slots.data() + k * width;
    MeshSet::Slot& s = meshes.slots[k];
    s.normal = {at[0], at[1], at[2]};
    s.shear = ContactLaw::History{};
    std::memcpy(static_cast<void*>(&s.shear), at + 3, (width - 3) * sizeof(double));
    s.used = used[k];
  }
  meshes.out.assign(meshes.mesh.size(), BoundaryLoad{});
}

}  // namespace furrow::simlink
