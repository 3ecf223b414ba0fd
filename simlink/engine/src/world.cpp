#include "furrow/simlink/world.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>

#include "furrow/common/error.hpp"
#include "bond_lanes.hpp"

namespace furrow::simlink {

namespace {

// Below this many items a loop runs on one thread: waking the team costs more than the loop.
constexpr std::size_t kParallelMin = 2048;

// Uniform cells over the bounding box of a set of points, counting-sorted so that each cell
// lists its points in ascending index order (deterministic).
struct CellGrid {
  Vec3 lo;
  double h = 1;
  int nx = 1, ny = 1, nz = 1;
  std::vector<std::int32_t> start, list;

  void build(const double* x, const double* y, const double* z, std::size_t n, double h_min) {
    Vec3 hi{-1e300, -1e300, -1e300};
    lo = {1e300, 1e300, 1e300};
    for (std::size_t i = 0; i < n; ++i) {
      lo.x = std::min(lo.x, x[i]); lo.y = std::min(lo.y, y[i]); lo.z = std::min(lo.z, z[i]);
      hi.x = std::max(hi.x, x[i]); hi.y = std::max(hi.y, y[i]); hi.z = std::max(hi.z, z[i]);
    }
    if (n == 0) lo = hi = {};
    h = h_min > 0 ? h_min : 1.0;
    // Keep the cell count proportional to N even if one particle flew far away; counted in
    // doubles, since a span of 1e100 m over a 1 cm cell is no int. A span that is not finite
    // (a particle gone to infinity) gets one cell: the search is then slow, never wrong.
    const Vec3 span = hi - lo;
    if (!(std::isfinite(span.x) && std::isfinite(span.y) && std::isfinite(span.z))) {
      nx = ny = nz = 1;
      h = std::numeric_limits<double>::infinity();
    } else {
      for (;;) {
        const double cx = std::floor(span.x / h) + 1, cy = std::floor(span.y / h) + 1, cz = std::floor(span.z / h) + 1;
        if (cx * cy * cz <= 8.0 * double(n) + 64.0) {
          nx = int(cx), ny = int(cy), nz = int(cz);
          break;
        }
        h *= 1.5;
      }
    }
    const std::size_t nc = std::size_t(nx) * ny * nz;
    start.assign(nc + 1, 0);
    list.resize(n);
    std::vector<std::int32_t> cell(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell[i] = cell_of({x[i], y[i], z[i]});
      ++start[cell[i] + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) list[fill[cell[i]]++] = std::int32_t(i);
  }
  int coord(double v, double l, int nmax) const {
    const double c = (v - l) / h;
    if (!(c > 0)) return 0;  // NaN too
    return c >= double(nmax - 1) ? nmax - 1 : int(c);
  }
  std::int32_t cell_of(Vec3 p) const {
    return std::int32_t((std::size_t(coord(p.z, lo.z, nz)) * ny + coord(p.y, lo.y, ny)) * nx +
                        coord(p.x, lo.x, nx));
  }
};

template <class T>
void permute(std::vector<T>& v, const std::vector<std::int32_t>& order) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
  v.swap(out);
}

// Local damping (PFC): a force opposing the velocity, proportional to the unbalanced force.
inline double damped(double f, double v, double alpha) {
  return alpha > 0 && v != 0 ? f - alpha * std::abs(f) * (v > 0 ? 1.0 : -1.0) : f;
}

}  // namespace

World::World() = default;

void World::grow_tables(int n) {
  if (n <= table_size_) return;
  std::vector<LinearContact> c(std::size_t(n) * n);
  std::vector<std::uint8_t> hc(std::size_t(n) * n, 0);
  std::vector<ParallelBondModel> b(std::size_t(n) * n);
  std::vector<std::uint8_t> hb(std::size_t(n) * n, 0);
  for (int a = 0; a < table_size_; ++a)
    for (int q = 0; q < table_size_; ++q) {
      c[a * n + q] = contact_table_[a * table_size_ + q];
      hc[a * n + q] = has_contact_[a * table_size_ + q];
      b[a * n + q] = bond_table_[a * table_size_ + q];
      hb[a * n + q] = has_bond_[a * table_size_ + q];
    }
  contact_table_.swap(c);
  has_contact_.swap(hc);
  bond_table_.swap(b);
  has_bond_.swap(hb);
  table_size_ = n;
}

int World::add_material(const Material& m) {
  if (!(m.density_kg_per_m3 > 0)) throw Error("material '" + m.name + "': density must be > 0");
  materials_.push_back(m);
  grow_tables(int(materials_.size()));
  return int(materials_.size()) - 1;
}

int World::material_index(const std::string& name) const {
  for (std::size_t k = 0; k < materials_.size(); ++k)
    if (materials_[k].name == name) return int(k);
  return -1;
}

void World::set_contact(int a, int b, const LinearContact& c) {
  if (a < 0 || b < 0 || a >= table_size_ || b >= table_size_) throw Error("set_contact: bad material index");
  contact_table_[a * table_size_ + b] = contact_table_[b * table_size_ + a] = c;
  has_contact_[a * table_size_ + b] = has_contact_[b * table_size_ + a] = 1;
  refresh_pair_damping();  // listed pairs of these materials get the new dashpots
}

void World::set_bond_model(int a, int b, const ParallelBondModel& m) {
  if (a < 0 || b < 0 || a >= table_size_ || b >= table_size_) throw Error("set_bond_model: bad material index");
  bond_table_[a * table_size_ + b] = bond_table_[b * table_size_ + a] = m;
  has_bond_[a * table_size_ + b] = has_bond_[b * table_size_ + a] = 1;
  // Bonds already made get their rupture gaps from the new model.
  bonds_.rupture_gap.clear();
  if (prepared_) rebuild_bond_rows();
}

const LinearContact* World::contact(int a, int b) const {
  return has_contact_[a * table_size_ + b] ? &contact_table_[a * table_size_ + b] : nullptr;
}
const ParallelBondModel* World::bond_model(int a, int b) const {
  return has_bond_[a * table_size_ + b] ? &bond_table_[a * table_size_ + b] : nullptr;
}

std::int64_t World::add_sphere(const SphereSpec& s) {
  if (!(s.radius > 0)) throw Error("sphere radius must be > 0");
  if (s.material < 0 || s.material >= int(materials_.size())) throw Error("sphere material index out of range");
  constexpr double pi = 3.14159265358979323846;
  const double m = materials_[s.material].density_kg_per_m3 * 4.0 / 3.0 * pi * s.radius * s.radius * s.radius;
  const double inertia = 0.4 * m * s.radius * s.radius;
  const std::int64_t id = std::int64_t(index_of_id_.size());
  index_of_id_.push_back(std::int64_t(p_.size()));
  p_.id.push_back(id);
  p_.x.push_back(s.position.x); p_.y.push_back(s.position.y); p_.z.push_back(s.position.z);
  p_.vx.push_back(s.velocity.x); p_.vy.push_back(s.velocity.y); p_.vz.push_back(s.velocity.z);
  p_.wx.push_back(s.angular_velocity.x); p_.wy.push_back(s.angular_velocity.y); p_.wz.push_back(s.angular_velocity.z);
  for (auto* v : {&p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz}) v->push_back(0.0);
  p_.radius.push_back(s.radius);
  p_.mass.push_back(m);
  p_.inertia.push_back(inertia);
  p_.material.push_back(s.material);
  p_.fixed.push_back(s.fixed ? 1 : 0);
  inv_mass_.push_back(s.fixed ? 0.0 : 1.0 / m);
  inv_inertia_.push_back(s.fixed ? 0.0 : 1.0 / inertia);
  xr_.push_back(s.position.x); yr_.push_back(s.position.y); zr_.push_back(s.position.z);
  prepared_ = false;  // new particles need a fresh neighbour list
  return id;
}

int World::add_wall(const Wall& w) {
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
  if (c.material < 0 || c.material >= int(materials_.size())) throw Error("wall '" + w.name + "': bad material");
  walls_.push_back(c);
  wall_offset_.push_back({});
  wall_offset_ref_.push_back({});
  wall_load_.push_back({});
  prepared_ = false;
  return int(walls_.size()) - 1;
}

int World::add_mesh(const TriangleMesh& m) {
  if (m.material < 0 || m.material >= int(materials_.size())) throw Error("mesh '" + m.name + "': bad material");
  const int k = int(meshes_.size());
  meshes_.push_back(m);
  for (const auto& t : m.triangles) {
    tris_.push_back(t);
    tri_mesh_.push_back(k);
    const Vec3 nn = cross(t.b - t.a, t.c - t.a);
    const double l = norm(nn);
    tri_normal_.push_back(l > 0 ? (1.0 / l) * nn : Vec3{0, 0, 1});
  }
  mesh_offset_.push_back({});
  mesh_offset_ref_.push_back({});
  mesh_load_.push_back({});
  prepared_ = false;
  return k;
}

void World::add_bond(std::int64_t id_a, std::int64_t id_b) {
  add_bond_no_rows(id_a, id_b);
  if (prepared_) rebuild_bond_rows();
}

void World::add_bond_no_rows(std::int64_t id_a, std::int64_t id_b) {
  if (id_a == id_b) throw Error("bond: a particle cannot bond to itself (id " + std::to_string(id_a) + ")");
  const std::size_t a = index_of(id_a), b = index_of(id_b);
  const ParallelBondModel* m = bond_model(p_.material[a], p_.material[b]);
  if (!m)
    throw Error("bond " + std::to_string(id_a) + "-" + std::to_string(id_b) + ": no bond model for materials '" +
                materials_[p_.material[a]].name + "' and '" + materials_[p_.material[b]].name + "'");
  bonds_.i.push_back(std::int32_t(a));
  bonds_.j.push_back(std::int32_t(b));
  bonds_.geom.push_back(bond_geometry(*m, p_.radius[a], p_.radius[b]));
  bonds_.forces.push_back({});
  bonds_.state.push_back(0);
  bond_slot_.push_back(std::int32_t(bonds_.serial.size()));
  bonds_.serial.push_back(std::int32_t(bonds_.serial.size()));
  bonds_unsorted_ = true;
  ++bond_counts_.intact;
}

std::size_t World::bond_all_within(double gap_m) {
  const std::size_t n = p_.size();
  if (n == 0) return 0;
  const double rmax = *std::max_element(p_.radius.begin(), p_.radius.end());
  CellGrid g;
  g.build(p_.x.data(), p_.y.data(), p_.z.data(), n, 2 * rmax + gap_m);
  std::size_t made = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi{p_.x[i], p_.y[i], p_.z[i]};
    const int cx = g.coord(xi.x, g.lo.x, g.nx), cy = g.coord(xi.y, g.lo.y, g.ny), cz = g.coord(xi.z, g.lo.z, g.nz);
    std::vector<std::int32_t> found;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy, z = cz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= g.nx || y >= g.ny || z >= g.nz) continue;
          const std::size_t c = (std::size_t(z) * g.ny + y) * g.nx + x;
          for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
            const std::int32_t j = g.list[k];
            if (std::size_t(j) <= i) continue;
            const double d = norm(Vec3{p_.x[j], p_.y[j], p_.z[j]} - xi);
            if (d - p_.radius[i] - p_.radius[j] < gap_m && bond_model(p_.material[i], p_.material[j]))
              found.push_back(j);
          }
        }
    std::sort(found.begin(), found.end());  // bond order independent of the cell layout
    for (auto j : found) {
      add_bond_no_rows(p_.id[i], p_.id[j]);
      ++made;
    }
  }
  if (prepared_) rebuild_bond_rows();
  return made;
}

double World::stable_time_step() const {
  double m_min = std::numeric_limits<double>::infinity(), r_max = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.fixed[i]) m_min = std::min(m_min, p_.mass[i]);
    r_max = std::max(r_max, p_.radius[i]);
  }
  double k = 0, beta = 0, kb = 0;
  constexpr double pi = 3.14159265358979323846;
  for (int a = 0; a < table_size_ * table_size_; ++a) {
    if (has_contact_[a]) {
      const auto& c = contact_table_[a];
      k = std::max({k, c.contact_normal_stiffness_n_per_m, c.contact_shear_stiffness_n_per_m});
      beta = std::max({beta, c.damping_ratio_normal, c.damping_ratio_shear});
    }
    if (has_bond_[a] && !bonds_.i.empty()) {
      const auto& b = bond_table_[a];
      const double rb = b.radius_multiplier * r_max;
      kb = std::max(kb, std::max(b.normal_stiffness_pa_per_m, b.shear_stiffness_pa_per_m) * pi * rb * rb);
    }
  }
  k += kb;
  if (!(k > 0) || !std::isfinite(m_min)) return std::numeric_limits<double>::infinity();
  return std::sqrt(m_min / k) * (std::sqrt(1 + beta * beta) - beta);
}

std::size_t World::index_of(std::int64_t id) const {
  if (id < 0 || id >= std::int64_t(index_of_id_.size())) throw Error("no particle with id " + std::to_string(id));
  return std::size_t(index_of_id_[id]);
}
Vec3 World::position(std::int64_t id) const { auto i = index_of(id); return {p_.x[i], p_.y[i], p_.z[i]}; }
Vec3 World::velocity(std::int64_t id) const { auto i = index_of(id); return {p_.vx[i], p_.vy[i], p_.vz[i]}; }
Vec3 World::angular_velocity(std::int64_t id) const { auto i = index_of(id); return {p_.wx[i], p_.wy[i], p_.wz[i]}; }
Vec3 World::force(std::int64_t id) const { auto i = index_of(id); return {p_.fx[i], p_.fy[i], p_.fz[i]}; }
Vec3 World::torque(std::int64_t id) const { auto i = index_of(id); return {p_.tx[i], p_.ty[i], p_.tz[i]}; }
double World::radius(std::int64_t id) const { return p_.radius[index_of(id)]; }
double World::mass(std::int64_t id) const { return p_.mass[index_of(id)]; }
void World::set_velocity(std::int64_t id, Vec3 v) {
  auto i = index_of(id);
  p_.vx[i] = v.x; p_.vy[i] = v.y; p_.vz[i] = v.z;
}
void World::set_angular_velocity(std::int64_t id, Vec3 w) {
  auto i = index_of(id);
  p_.wx[i] = w.x; p_.wy[i] = w.y; p_.wz[i] = w.z;
}

// ---------------------------------------------------------------- neighbour lists

const char* World::bond_kernel() { return bond_lanes::chosen_step_name(); }

void World::apply_permutation(const std::vector<std::int32_t>& order) {
  for (auto* v : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz, &p_.fx, &p_.fy, &p_.fz,
                  &p_.tx, &p_.ty, &p_.tz, &p_.radius, &p_.mass, &p_.inertia, &inv_mass_, &inv_inertia_, &xr_,
                  &yr_, &zr_})
    permute(*v, order);
  permute(p_.id, order);
  permute(p_.material, order);
  permute(p_.fixed, order);
  std::vector<std::int32_t> inverse(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) inverse[order[k]] = std::int32_t(k);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::int64_t(k);
  for (auto& b : bonds_.i) b = inverse[b];
  for (auto& b : bonds_.j) b = inverse[b];
  bonds_unsorted_ = true;
}

void World::sort_bonds_by_owner() {
  const std::size_t nb = bonds_.i.size();
  std::vector<std::int32_t> order(nb);
  std::iota(order.begin(), order.end(), 0);
  // Ties broken by serial: a particle's bonds keep the order they were added in, so every sum
  // over them is the same as with the bonds unsorted.
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return bonds_.i[a] != bonds_.i[b] ? bonds_.i[a] < bonds_.i[b] : bonds_.serial[a] < bonds_.serial[b];
  });
  permute(bonds_.i, order);
  permute(bonds_.j, order);
  permute(bonds_.geom, order);
  permute(bonds_.forces, order);
  permute(bonds_.state, order);
  permute(bonds_.serial, order);
  if (bonds_.rupture_gap.size() == nb) permute(bonds_.rupture_gap, order);
  if (bonds_.stiffness.size() == nb) permute(bonds_.stiffness, order);
  bond_slot_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) bond_slot_[bonds_.serial[b]] = std::int32_t(b);
  bonds_unsorted_ = false;
}

void World::rebuild_bond_rows() {
  const std::size_t n = p_.size();
  // Bonds are only ever added, so a size change means the list (and each sphere's share of its
  // water) changed; broken bonds keep their share, so a restart sees the same gaps.
  if (bonds_.rupture_gap.size() != bonds_.i.size()) {
    std::vector<std::int32_t> z(n, 0);
    for (std::size_t b = 0; b < bonds_.i.size(); ++b) ++z[bonds_.i[b]], ++z[bonds_.j[b]];
    bonds_.rupture_gap.assign(bonds_.i.size(), std::numeric_limits<double>::infinity());
    bonds_.stiffness.resize(bonds_.i.size());
    for (std::size_t b = 0; b < bonds_.i.size(); ++b) {
      const std::int32_t i = bonds_.i[b], j = bonds_.j[b];
      const ParallelBondModel& m = bond_table_[p_.material[i] * table_size_ + p_.material[j]];
      bonds_.stiffness[b] = bond_stiffness(m, bonds_.geom[b]);
      if (!(m.rupture_moisture_by_mass > 0)) continue;
      const double water_i = m.rupture_moisture_by_mass * p_.mass[i] / kWaterDensityKgPerM3;
      const double water_j = m.rupture_moisture_by_mass * p_.mass[j] / kWaterDensityKgPerM3;
      bonds_.rupture_gap[b] = liquid_bridge_rupture_gap(water_i / z[i] + water_j / z[j]);
    }
  }
  if (bonds_unsorted_) sort_bonds_by_owner();
  const bool slabs = slab_of_.size() == n;
  bond_own_start_.assign(n + 1, 0);
  bond_leftover_.clear();
  auto crosses = [&](std::size_t b) { return !slabs || std::abs(slab_of_[bonds_.i[b]] - slab_of_[bonds_.j[b]]) > 1; };
  for (std::size_t b = 0; b < bonds_.i.size(); ++b)
    if (!crosses(b)) ++bond_own_start_[bonds_.i[b] + 1];
  for (std::size_t i = 0; i < n; ++i) bond_own_start_[i + 1] += bond_own_start_[i];
  bond_own_.resize(bond_own_start_[n]);
  std::vector<std::int32_t> fill(bond_own_start_.begin(), bond_own_start_.end() - 1);
  for (std::size_t b = 0; b < bonds_.i.size(); ++b) {
    if (crosses(b)) bond_leftover_.push_back(std::int32_t(b));
    else bond_own_[fill[bonds_.i[b]]++] = std::int32_t(b);
  }
  slab_bond_start_.assign(slab_start_.size(), 0);
  slab_bonds_.clear();
  if (slabs) {
    slab_bonds_.reserve(bond_own_.size());
    for (std::size_t q = 0; q + 1 < slab_start_.size(); ++q) {
      for (std::int32_t r = slab_start_[q]; r < slab_start_[q + 1]; ++r) {
        const std::int32_t i = slab_rows_[r];
        slab_bonds_.insert(slab_bonds_.end(), bond_own_.begin() + bond_own_start_[i],
                           bond_own_.begin() + bond_own_start_[i + 1]);
      }
      slab_bond_start_[q + 1] = std::int32_t(slab_bonds_.size());
    }
  }
  // The leftovers are summed serially in the order the bonds were added.
  std::sort(bond_leftover_.begin(), bond_leftover_.end(),
            [&](std::int32_t a, std::int32_t b) { return bonds_.serial[a] < bonds_.serial[b]; });
}

void World::rebuild() {
  const std::size_t n = p_.size();
  ++rebuilds_;
  xr_ = p_.x; yr_ = p_.y; zr_ = p_.z;
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  std::vector<std::int64_t> perm_old(n);
  std::iota(perm_old.begin(), perm_old.end(), 0);
  if (sort_interval_ > 0 && (rebuilds_ - 1) % std::size_t(sort_interval_) == 0 && n > 0) {
    // Sort particles by cell so that neighbours sit close in memory, with the slabs' axis (the
    // packing's longest, see build_slabs) as the slowest-varying key: each slab, and so each
    // thread's run of slabs, is then one stretch of memory.
    const double* c[3] = {xr_.data(), yr_.data(), zr_.data()};
    const int axis = longest_axis().axis;
    if (axis != 2) std::swap(c[axis], c[2]);
    CellGrid g;
    g.build(c[0], c[1], c[2], n, 2 * rmax + skin_);
    apply_permutation(g.list);
    for (std::size_t k = 0; k < n; ++k) perm_old[k] = g.list[k];
  }
  build_neighbours(perm_old);
  wall_offset_ref_ = wall_offset_;
  mesh_offset_ref_ = mesh_offset_;
}

void World::build_neighbours(const std::vector<std::int64_t>& perm_old) {
  const std::size_t n = p_.size();
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  const double skin = skin_;
  CellGrid g;
  g.build(xr_.data(), yr_.data(), zr_.data(), n, 2 * rmax + skin);

  // Keep the old list to carry shear histories over (matched by partner).
  std::vector<std::int32_t> old_start, old_j;
  std::vector<Vec3> old_shear;
  old_start.swap(nbr_start_);
  old_j.swap(nbr_j_);
  old_shear.swap(pair_shear_);
  const bool have_old = old_start.size() == n + 1;

  // --- sphere pairs, one contiguous chunk of particles per thread
  // What the search reads of each candidate, interleaved: one cache line a candidate, not four.
  search_pos_.resize(n);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) search_pos_[i] = {xr_[i], yr_[i], zr_[i], p_.radius[i]};
  const HotPos* S = search_pos_.data();
  std::vector<std::int32_t> count(n, 0);
  const int max_threads = omp_get_max_threads();
  std::vector<std::vector<std::int32_t>> local(max_threads);
  std::vector<std::size_t> chunk_begin(max_threads + 1, n);
  int used_threads = 1;
#pragma omp parallel if (n >= kParallelMin)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    used_threads = nt;
    const std::size_t b = n * t / nt, e = n * (t + 1) / nt;
    chunk_begin[t] = b;
    // Filled in a vector of this thread's own: the threads' vectors side by side in `local`
    // share a cache line, and every push_back would move it between the cores.
    std::vector<std::int32_t> out;
    out.reserve(std::size_t(8) * (e - b));
    for (std::size_t i = b; i < e; ++i) {
      const double xi = xr_[i], yi = yr_[i], zi = zr_[i], ri = p_.radius[i];
      const int cx = g.coord(xi, g.lo.x, g.nx), cy = g.coord(yi, g.lo.y, g.ny), cz = g.coord(zi, g.lo.z, g.nz);
      std::int32_t c0 = 0;
      const std::int32_t* L = g.list.data();
      const auto self = std::int32_t(i);
      for (int dz = -1; dz <= 1; ++dz) {
        const int z = cz + dz;
        if (z < 0 || z >= g.nz) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int y = cy + dy;
          if (y < 0 || y >= g.ny) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = cx + dx;
            if (x < 0 || x >= g.nx) continue;
            const std::size_t c = (std::size_t(z) * g.ny + y) * g.nx + x;
            // A cell lists its particles in ascending index and the list is half (j > i): skip
            // to the first j > i. Just after a sort the cells ordered before i's hold only
            // lower indices, so they cost one load each instead of a pass over their spheres.
            std::int32_t k = g.start[c];
            const std::int32_t k_end = g.start[c + 1];
            if (k == k_end || L[k_end - 1] <= self) continue;
            if (L[k] <= self) k = std::int32_t(std::upper_bound(L + k, L + k_end, self) - L);
            for (; k < k_end; ++k) {
              const std::int32_t j = L[k];
              const HotPos q = S[j];
              const double ddx = q.x - xi, ddy = q.y - yi, ddz = q.z - zi;
              const double cut = ri + q.r + skin;
              if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) {
                out.push_back(j);
                ++c0;
              }
            }
          }
        }
      }
      count[i] = c0;
    }
    local[t] = std::move(out);
  }
  nbr_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) nbr_start_[i + 1] = nbr_start_[i] + count[i];
  nbr_j_.resize(nbr_start_[n]);
  for (int t = 0; t < used_threads; ++t)
    std::copy(local[t].begin(), local[t].end(), nbr_j_.begin() + nbr_start_[chunk_begin[t]]);
  pair_shear_.assign(nbr_j_.size(), Vec3{});
  refresh_pair_damping();
  build_slabs();

  if (have_old) {
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t i = 0; i < n; ++i) {
      for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
        const std::size_t j = nbr_j_[k];
        std::int64_t a = perm_old[i], b = perm_old[j];
        if (a > b) std::swap(a, b);
        for (std::int32_t q = old_start[a]; q < old_start[a + 1]; ++q)
          if (old_j[q] == b) {
            pair_shear_[k] = old_shear[q];
            break;
          }
      }
    }
  }
  // --- walls: entries for particles within radius + boundary skin
  {
    const double skin = boundary_skin_;
    std::vector<std::int32_t> o_start, o_idx;
    std::vector<Vec3> o_shear;
    o_start.swap(wall_start_);
    o_idx.swap(wall_idx_);
    o_shear.swap(wall_shear_);
    const bool have = o_start.size() == n + 1;
    std::vector<std::int32_t> wc(n, 0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p{xr_[i], yr_[i], zr_[i]};
      WallTouch t;
      for (std::size_t w = 0; w < walls_.size(); ++w)
        if (touch_wall(walls_[w], wall_offset_[w], p, p_.radius[i] + skin, t)) ++wc[i];
    }
    wall_start_.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) wall_start_[i + 1] = wall_start_[i] + wc[i];
    wall_idx_.resize(wall_start_[n]);
    wall_shear_.assign(wall_idx_.size(), Vec3{});
    wall_out_.assign(wall_idx_.size(), BoundaryLoad{});
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p{xr_[i], yr_[i], zr_[i]};
      WallTouch t;
      std::int32_t e = wall_start_[i];
      for (std::size_t w = 0; w < walls_.size(); ++w)
        if (touch_wall(walls_[w], wall_offset_[w], p, p_.radius[i] + skin, t)) {
          wall_idx_[e] = std::int32_t(w);
          if (have) {
            const auto oi = perm_old[i];
            for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
              if (o_idx[q] == std::int32_t(w)) wall_shear_[e] = o_shear[q];
          }
          ++e;
        }
    }
  }

  // --- meshes: (particle, triangle) candidates from the cells each triangle's box covers
  {
    std::vector<std::int32_t> o_start, o_mesh;
    std::vector<MeshSlot> o_slots;
    o_start.swap(mp_start_);
    o_mesh.swap(mp_mesh_);
    o_slots.swap(mp_slots_);
    const bool have = o_start.size() == n + 1;
    std::vector<std::pair<std::int32_t, std::int32_t>> cand;  // (particle, triangle)
    if (n > 0) {
      for (std::size_t t = 0; t < tris_.size(); ++t) {
        const Vec3 off = mesh_offset_[tri_mesh_[t]];
        const Triangle tr{tris_[t].a + off, tris_[t].b + off, tris_[t].c + off};
        const double skin = boundary_skin_;
        const double reach = rmax + skin;
        const Vec3 lo{std::min({tr.a.x, tr.b.x, tr.c.x}) - reach, std::min({tr.a.y, tr.b.y, tr.c.y}) - reach,
                      std::min({tr.a.z, tr.b.z, tr.c.z}) - reach};
        const Vec3 hi{std::max({tr.a.x, tr.b.x, tr.c.x}) + reach, std::max({tr.a.y, tr.b.y, tr.c.y}) + reach,
                      std::max({tr.a.z, tr.b.z, tr.c.z}) + reach};
        const double gx = g.lo.x + g.nx * g.h, gy = g.lo.y + g.ny * g.h, gz = g.lo.z + g.nz * g.h;
        if (hi.x < g.lo.x || hi.y < g.lo.y || hi.z < g.lo.z || lo.x > gx || lo.y > gy || lo.z > gz) continue;
        const int x0 = g.coord(lo.x, g.lo.x, g.nx), x1 = g.coord(hi.x, g.lo.x, g.nx);
        const int y0 = g.coord(lo.y, g.lo.y, g.ny), y1 = g.coord(hi.y, g.lo.y, g.ny);
        const int z0 = g.coord(lo.z, g.lo.z, g.nz), z1 = g.coord(hi.z, g.lo.z, g.nz);
        for (int z = z0; z <= z1; ++z)
          for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
              const std::size_t c = (std::size_t(z) * g.ny + y) * g.nx + x;
              for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
                const std::int32_t i = g.list[k];
                const Vec3 p{xr_[i], yr_[i], zr_[i]};
                Feature f;
                const Vec3 q = closest_point_on_triangle(tr, p, f);
                const double cut = p_.radius[i] + skin;
                if (norm2(p - q) < cut * cut) cand.push_back({i, std::int32_t(t)});
              }
            }
      }
    }
    // Group by particle, keeping triangle order (so mesh order) within a particle.
    std::vector<std::int32_t> cs(n + 1, 0);
    for (auto& c : cand) ++cs[c.first + 1];
    for (std::size_t i = 0; i < n; ++i) cs[i + 1] += cs[i];
    cand_tri_.resize(cand.size());
    {
      std::vector<std::int32_t> fill(cs.begin(), cs.end() - 1);
      for (auto& c : cand) cand_tri_[fill[c.first]++] = c.second;
      for (std::size_t i = 0; i < n; ++i) std::sort(cand_tri_.begin() + cs[i], cand_tri_.begin() + cs[i + 1]);
    }
    mp_start_.assign(n + 1, 0);
    mp_mesh_.clear();
    mp_tri_begin_.clear();
    mp_tri_end_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::int32_t k = cs[i]; k < cs[i + 1]; ++k) {
        const std::int32_t m = tri_mesh_[cand_tri_[k]];
        if (k == cs[i] || m != mp_mesh_.back()) {
          mp_mesh_.push_back(m);
          mp_tri_begin_.push_back(k);
          mp_tri_end_.push_back(k);
        }
        mp_tri_end_.back() = k + 1;
      }
      mp_start_[i + 1] = std::int32_t(mp_mesh_.size());
    }
    mp_slots_.assign(mp_mesh_.size() * kMeshSlots, MeshSlot{});
    mp_out_.assign(mp_mesh_.size(), BoundaryLoad{});
    if (have) {
      for (std::size_t i = 0; i < n; ++i) {
        const auto oi = perm_old[i];
        for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1]; ++e)
          for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
            if (o_mesh[q] == mp_mesh_[e])
              std::copy(o_slots.begin() + q * kMeshSlots, o_slots.begin() + (q + 1) * kMeshSlots,
                        mp_slots_.begin() + e * kMeshSlots);
      }
    }
  }
}

void World::refresh_pair_damping() {
  const std::size_t n = p_.size();
  pair_damp_.assign(nbr_j_.size(), ContactDamping{});
  if (nbr_start_.size() != n + 1) return;
  const int ts = table_size_;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
      const std::size_t j = std::size_t(nbr_j_[k]);
      const int pair = p_.material[i] * ts + p_.material[j];
      if (!has_contact_[pair]) continue;
      const double inv = inv_mass_[i] + inv_mass_[j];
      const double m_eff = inv > 0 ? 1.0 / inv : p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]);
      pair_damp_[k] = contact_damping(contact_table_[pair], m_eff);
    }
}

World::SlabRun World::thread_slabs(int t, int nt) const {
  // Slab boundaries nearest to equal shares of the particles; contiguous runs, covering all.
  const int ns = int(slab_start_.size()) - 1;
  if (ns <= 0) return {0, 0};
  auto cut = [&](int k) {
    if (k <= 0) return 0;
    if (k >= nt) return ns;
    const auto target = std::int32_t(std::int64_t(slab_start_[ns]) * k / nt);
    return int(std::lower_bound(slab_start_.begin(), slab_start_.begin() + ns, target) - slab_start_.begin());
  };
  return {cut(t), cut(t + 1)};
}

World::AxisExtent World::longest_axis() const {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < xr_.size(); ++i) {
    lo = {std::min(lo.x, xr_[i]), std::min(lo.y, yr_[i]), std::min(lo.z, zr_[i])};
    hi = {std::max(hi.x, xr_[i]), std::max(hi.y, yr_[i]), std::max(hi.z, zr_[i])};
  }
  AxisExtent a{0, lo.x, hi.x - lo.x};
  if (hi.y - lo.y > a.length) a = {1, lo.y, hi.y - lo.y};
  if (hi.z - lo.z > a.length) a = {2, lo.z, hi.z - lo.z};
  return a;
}

void World::build_slabs() {
  const std::size_t n = p_.size();
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, p_.radius[i]);
  const AxisExtent along = longest_axis();
  const double* axis = along.axis == 0 ? xr_.data() : along.axis == 1 ? yr_.data() : zr_.data();
  const double a0 = along.low, len = along.length;
  const double cutoff = 2 * rmax + skin_;
  // In doubles first: a span of 1e100 m (a particle thrown far away) or NaN is no int.
  const double slabs = len / cutoff;
  const int ns = n == 0 || !(slabs >= 2) ? 1 : slabs >= 4096 ? 4096 : int(slabs);
  const double width = ns > 1 ? len / ns : 1.0;  // >= cutoff
  std::vector<std::int32_t>& slab = slab_of_;
  slab.resize(n);
  slab_start_.assign(std::size_t(ns) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = ns > 1 ? (axis[i] - a0) / width : 0;
    slab[i] = !(at > 0) ? 0 : at >= double(ns - 1) ? ns - 1 : int(at);
    ++slab_start_[slab[i] + 1];
  }
  for (int q = 0; q < ns; ++q) slab_start_[q + 1] += slab_start_[q];
  slab_rows_.resize(n);
  std::vector<std::int32_t> fill(slab_start_.begin(), slab_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) slab_rows_[fill[slab[i]]++] = std::int32_t(i);
  rebuild_bond_rows();  // which bonds can go with their slab depends on the slabs
}

// ---------------------------------------------------------------- forces

void World::compute_forces(double dt, double kick_h) {
  const std::size_t n = p_.size();
  const int ts = table_size_;
  std::size_t pair_contacts = 0, boundary_contacts = 0;
  const double* X = p_.x.data(); const double* Y = p_.y.data(); const double* Z = p_.z.data();
  const double* VX = p_.vx.data(); const double* VY = p_.vy.data(); const double* VZ = p_.vz.data();
  const double* WX = p_.wx.data(); const double* WY = p_.wy.data(); const double* WZ = p_.wz.data();
  const double* R = p_.radius.data();
  const double* M = p_.mass.data();
  const double* IM = inv_mass_.data();
  const std::int32_t* MAT = p_.material.data();

  // 1. Sphere-sphere contacts, added straight into the particles' accumulators, slab colour by
  //    slab colour (see build_slabs).
  hot_pos_.resize(n);
  hot_vel_.resize(n);
  hot_acc_.resize(n);
  HotPos* P = hot_pos_.data();
  HotVel* V = hot_vel_.data();
  HotAcc* A = hot_acc_.data();
  // The bonds' step, in lanes over bonds (bond_lanes.hpp): each slab steps its own bonds before
  // its pairs, and the pair loop adds their results in its own order.
  const std::size_t nb = bonds_.i.size();
  bond_push_.resize(nb);
  bond_outcome_.resize(nb);
  bond_lanes::Batch batch;
  static_assert(sizeof(HotPos) == 4 * sizeof(double) && sizeof(HotVel) == 6 * sizeof(double));
  batch.pos = reinterpret_cast<const double*>(P);
  batch.vel = reinterpret_cast<const double*>(V);
  batch.i = bonds_.i.data();
  batch.j = bonds_.j.data();
  batch.state = bonds_.state.data();
  batch.forces = bonds_.forces.data();
  batch.constants = bonds_.stiffness.data();
  batch.rupture_gap = bonds_.rupture_gap.data();
  batch.dt = dt;
  batch.push = bond_push_.data();
  batch.outcome = bond_outcome_.data();
  const bond_lanes::StepFn bond_step = bond_lanes::chosen_step();
  bond_lanes::Batch slab_batch = batch, leftover_batch = batch;
  slab_batch.order = slab_bonds_.data();
  leftover_batch.order = bond_leftover_.data();
  std::size_t broke_t = 0, broke_s = 0;
  // Each thread keeps the same run of slabs in every loop of the step (thread_slabs), so the
  // particle data it fills, accumulates into and integrates stays in its own core's cache.
  const int team = n >= kParallelMin ? omp_get_max_threads() : 1;
  if (slab_claims_.size() < std::size_t(3 * team)) slab_claims_ = std::vector<SlabClaim>(std::size_t(3 * team));
  const std::size_t last_entry = nbr_j_.empty() ? 0 : nbr_j_.size() - 1;
  constexpr std::size_t kPrefetchAhead = 8;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : pair_contacts, broke_t, broke_s)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const SlabRun own = thread_slabs(t, nt);
    for (int colour = 0; colour < 3; ++colour) slab_claims_[std::size_t(colour * nt + t)].next.store(0);
    for (std::int32_t r = slab_start_[own.first]; r < slab_start_[own.last]; ++r) {
      const std::int32_t i = slab_rows_[r];
      P[i] = {X[i], Y[i], Z[i], R[i]};
      V[i] = {{VX[i], VY[i], VZ[i]}, {WX[i], WY[i], WZ[i]}};
      A[i] = {};
    }
#pragma omp barrier
    for (int colour = 0; colour < 3; ++colour) {
      if (colour > 0) {
#pragma omp barrier
      }
      // A thread first takes the slabs of this colour in its own run, then helps with the
      // others' (claimed one at a time), so the load balances without scattering the data.
      for (int step = 0; step < nt; ++step) {
        const int u = (t + step) % nt;
        const SlabRun run = thread_slabs(u, nt);
        const int first = run.first + (colour - run.first % 3 + 3) % 3;
        const int m = first < run.last ? (run.last - first + 2) / 3 : 0;
        std::atomic<int>& claim = slab_claims_[std::size_t(colour * nt + u)].next;
        for (int k = claim.fetch_add(1, std::memory_order_relaxed); k < m;
             k = claim.fetch_add(1, std::memory_order_relaxed)) {
        const int sl = first + 3 * k;
        if (slab_bond_start_[sl] < slab_bond_start_[sl + 1])
          bond_step(slab_batch, std::size_t(slab_bond_start_[sl]), std::size_t(slab_bond_start_[sl + 1]));
        for (std::int32_t r = slab_start_[sl]; r < slab_start_[sl + 1]; ++r) {
          const std::int32_t i = slab_rows_[r];
          const Vec3 xi{P[i].x, P[i].y, P[i].z}, vi = V[i].v, wi = V[i].w;
          const double ri = P[i].r;
          Vec3 fi{}, ti{};
          for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
            // The partners are scattered in memory where the hardware cannot guess them; ask for
            // the one eight entries ahead now (position, velocity, accumulator), so it is in cache
            // when it is needed. A hint only: nothing computed changes.
            {
              const std::int32_t ahead = nbr_j_[std::min(std::size_t(k) + kPrefetchAhead, last_entry)];
              __builtin_prefetch(&P[ahead]);
              __builtin_prefetch(&V[ahead]);
              __builtin_prefetch(&A[ahead], 1);
            }
            const std::int32_t j = nbr_j_[k];
            const Vec3 d{P[j].x - xi.x, P[j].y - xi.y, P[j].z - xi.z};
            const double d2 = norm2(d), rs = ri + P[j].r;
            if (d2 >= rs * rs || d2 == 0 || !has_contact_[MAT[i] * ts + MAT[j]]) {
              pair_shear_[k] = Vec3{};
              continue;
            }
            const double dist = std::sqrt(d2);
            const Vec3 nn = (1.0 / dist) * d;
            const double overlap = rs - dist;
            const Vec3 ai = (ri - 0.5 * overlap) * nn, aj = -(P[j].r - 0.5 * overlap) * nn;
            const Vec3 vj = V[j].v, wj = V[j].w;
            const Vec3 vrel = (vj + cross(wj, aj)) - (vi + cross(wi, ai));
            const ContactForce cf = evaluate_linear_contact(contact_table_[MAT[i] * ts + MAT[j]], nn, overlap, vrel,
                                                            pair_damp_[k], dt, pair_shear_[k]);
            fi += cf.force;
            ti += cross(ai, cf.force);
            const Vec3 tj = cross(aj, -cf.force);
            A[j].f -= cf.force;
            A[j].t += tj;
            if (cf.normal_force > 0) ++pair_contacts;
          }
          for (std::int32_t k = bond_own_start_[i]; k < bond_own_start_[i + 1]; ++k) {
            const std::int32_t b = bond_own_[k];
            const int r = bond_outcome_[b];
            if (r == 0) {
              const BondPush& push = bond_push_[b];
              const std::int32_t j = bonds_.j[b];
              fi += push.f;
              ti += push.ti;
              A[j].f -= push.f;
              A[j].t += push.tj;
            } else if (r == 1) {
              ++broke_t;
            } else if (r == 2) {
              ++broke_s;
            }
          }
          A[i].f += fi;
          A[i].t += ti;
        }
        }
      }
    }
  }

  // 2. Bonds stretched across slabs, serially in bond order.
  bond_step(leftover_batch, 0, bond_leftover_.size());
  for (const std::int32_t b : bond_leftover_) {
    const int r = bond_outcome_[b];
    if (r == 1) ++broke_t;
    if (r == 2) ++broke_s;
    if (r != 0) continue;
    const BondPush& push = bond_push_[b];
    const std::int32_t i = bonds_.i[b], j = bonds_.j[b];
    A[i].f += push.f;
    A[i].t += push.ti;
    A[j].f -= push.f;
    A[j].t += push.tj;
  }
  bond_counts_.broken_tensile += broke_t;
  bond_counts_.broken_shear += broke_s;
  bond_counts_.intact -= broke_t + broke_s;

  // 3. Per particle: sum the slots in a fixed order, add walls and meshes.
  const Vec3 g = gravity_;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : boundary_contacts)
  {
    const SlabRun own = thread_slabs(omp_get_thread_num(), omp_get_num_threads());
    for (std::int32_t row = slab_start_[own.first]; row < slab_start_[own.last]; ++row) {
      const std::size_t i = std::size_t(slab_rows_[row]);
      Vec3 f = A[i].f;
      if (!p_.fixed[i]) f += M[i] * g;
      Vec3 t = A[i].t;
      const Vec3 xi{X[i], Y[i], Z[i]}, vi{VX[i], VY[i], VZ[i]}, wi{WX[i], WY[i], WZ[i]};
      const double ri = R[i];
      const double m_eff = p_.fixed[i] ? M[i] : 1.0 / IM[i];
      for (std::int32_t e = wall_start_[i]; e < wall_start_[i + 1]; ++e) {
        const int w = wall_idx_[e];
        const Wall& wl = walls_[w];
        WallTouch tc;
        if (!has_contact_[MAT[i] * ts + wl.material] || !touch_wall(wl, wall_offset_[w], xi, ri, tc)) {
          wall_shear_[e] = Vec3{};
          wall_out_[e] = BoundaryLoad{};
          continue;
        }
        const Vec3 nn = -tc.normal;  // from the particle to the wall
        const Vec3 a = tc.point - xi;
        const Vec3 vrel = wl.velocity - (vi + cross(wi, a));
        const ContactForce cf = evaluate_linear_contact(contact_table_[MAT[i] * ts + wl.material], nn,
                                                        ri - tc.distance, vrel, m_eff, dt, wall_shear_[e]);
        f += cf.force;
        t += cross(a, cf.force);
        wall_out_[e] = {-cf.force, cross(tc.point - (wl.point + wall_offset_[w]), -cf.force)};
        if (cf.normal_force > 0) ++boundary_contacts;
      }
      for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1]; ++e) {
        const int m = mp_mesh_[e];
        const TriangleMesh& mesh = meshes_[m];
        const Vec3 off = mesh_offset_[m];
        const Vec3 pl = xi - off;  // particle centre in the mesh's frame at time 0
        // Touching triangles; faces first, then edges, then vertices, nearest first.
        struct Touch {
          Vec3 q;
          double dist;
          int feature;
          std::int32_t tri;
        };
        constexpr int kMaxTouch = 16;
        Touch touch[kMaxTouch];
        int nt = 0;
        for (std::int32_t k = mp_tri_begin_[e]; k < mp_tri_end_[e] && nt < kMaxTouch; ++k) {
          Feature ft;
          const Vec3 q = closest_point_on_triangle(tris_[cand_tri_[k]], pl, ft);
          const double d2 = norm2(pl - q);
          if (d2 < ri * ri) touch[nt++] = {q, std::sqrt(d2), int(ft), cand_tri_[k]};
        }
        std::sort(touch, touch + nt, [](const Touch& a, const Touch& b) {
          return a.feature != b.feature ? a.feature < b.feature : (a.dist != b.dist ? a.dist < b.dist : a.tri < b.tri);
        });
        // An edge or vertex touch whose point lies on a triangle already touched is the same
        // contact seen from a neighbouring triangle: drop it, so shared edges count once.
        Touch keep[kMeshSlots];
        int nk = 0;
        const double tol = 1e-9 * ri;
        for (int c = 0; c < nt && nk < kMeshSlots; ++c) {
          bool dup = false;
          for (int a = 0; a < nk && !dup; ++a) {
            if (touch[c].feature == int(Feature::face)) break;
            Feature ft;
            const Vec3 q = closest_point_on_triangle(tris_[keep[a].tri], touch[c].q, ft);
            dup = norm2(q - touch[c].q) <= tol * tol;
          }
          if (!dup) keep[nk++] = touch[c];
        }
        MeshSlot* slots = &mp_slots_[std::size_t(e) * kMeshSlots];
        MeshSlot fresh[kMeshSlots];
        bool taken[kMeshSlots] = {false, false, false, false};
        BoundaryLoad load{};
        const bool has = has_contact_[MAT[i] * ts + mesh.material];
        for (int c = 0; c < nk && has; ++c) {
          const Touch& tc = keep[c];
          const Vec3 nout = tc.dist > 0 ? (1.0 / tc.dist) * (pl - tc.q) : tri_normal_[tc.tri];
          // Carry the shear spring of the previous step's contact with the most similar normal
          // (so it survives the move from one triangle to the next).
          int best = -1;
          double best_dot = 0.7;
          for (int s = 0; s < kMeshSlots; ++s)
            if (slots[s].used && !taken[s] && dot(slots[s].normal, nout) > best_dot) {
              best = s;
              best_dot = dot(slots[s].normal, nout);
            }
          Vec3 shear{};
          if (best >= 0) {
            taken[best] = true;
            shear = slots[best].shear;
          }
          const Vec3 qw = tc.q + off;
          const Vec3 a = qw - xi;
          const Vec3 vrel = mesh.velocity - (vi + cross(wi, a));
          const ContactForce cf = evaluate_linear_contact(contact_table_[MAT[i] * ts + mesh.material], -nout,
                                                          ri - tc.dist, vrel, m_eff, dt, shear);
          fresh[c] = {nout, shear, 1};
          f += cf.force;
          t += cross(a, cf.force);
          load.force -= cf.force;
          load.moment += cross(qw - (mesh.reference_point + off), -cf.force);
          if (cf.normal_force > 0) ++boundary_contacts;
        }
        for (int s = 0; s < kMeshSlots; ++s) slots[s] = fresh[s];
        mp_out_[e] = load;
      }
      p_.fx[i] = f.x; p_.fy[i] = f.y; p_.fz[i] = f.z;
      p_.tx[i] = t.x; p_.ty[i] = t.y; p_.tz[i] = t.z;
      // Second half kick of velocity Verlet, fused here to save a pass over the particles.
      if (kick_h > 0 && !p_.fixed[i]) {
        const double alpha = local_damping_, im = IM[i], ii = inv_inertia_[i];
        p_.vx[i] += kick_h * im * damped(f.x, p_.vx[i], alpha);
        p_.vy[i] += kick_h * im * damped(f.y, p_.vy[i], alpha);
        p_.vz[i] += kick_h * im * damped(f.z, p_.vz[i], alpha);
        p_.wx[i] += kick_h * ii * damped(t.x, p_.wx[i], alpha);
        p_.wy[i] += kick_h * ii * damped(t.y, p_.wy[i], alpha);
        p_.wz[i] += kick_h * ii * damped(t.z, p_.wz[i], alpha);
      }
    }
  }
  n_pair_contacts_ = pair_contacts;
  n_boundary_contacts_ = boundary_contacts;

  // 4. Boundary totals, summed serially in entry order.
  for (auto& l : wall_load_) l = {};
  for (std::size_t e = 0; e < wall_idx_.size(); ++e) {
    wall_load_[wall_idx_[e]].force += wall_out_[e].force;
    wall_load_[wall_idx_[e]].moment += wall_out_[e].moment;
  }
  for (auto& l : mesh_load_) l = {};
  for (std::size_t e = 0; e < mp_mesh_.size(); ++e) {
    mesh_load_[mp_mesh_[e]].force += mp_out_[e].force;
    mesh_load_[mp_mesh_[e]].moment += mp_out_[e].moment;
  }
}

// ---------------------------------------------------------------- integration

void World::prepare() {
  if (!(dt_ > 0)) throw Error("time step not set (must be > 0)");
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : p_.radius) rmin = std::min(rmin, r);
  skin_ = skin_user_ > 0 ? skin_user_ : (std::isfinite(rmin) ? 0.2 * rmin : 1e-3);
  boundary_skin_ = boundary_skin_user_ > 0 ? boundary_skin_user_ : skin_;
  nbr_start_.clear();  // no history to carry into a fresh set-up
  wall_start_.clear();
  mp_start_.clear();
  rebuild();
  rebuild_bond_rows();
  // The first evaluation sees the initial state: no motion has happened yet, so the shear
  // springs and bonds get no increment (dt = 0).
  compute_forces(0.0, 0.0);
  prepared_ = true;
}

double World::boundary_displacement() const {
  double m = 0;
  for (std::size_t w = 0; w < walls_.size(); ++w) m = std::max(m, norm(wall_offset_[w] - wall_offset_ref_[w]));
  for (std::size_t k = 0; k < meshes_.size(); ++k) m = std::max(m, norm(mesh_offset_[k] - mesh_offset_ref_[k]));
  return m;
}

void World::step(std::int64_t count) {
  if (!prepared_) prepare();
  const std::size_t n = p_.size();
  const double dt = dt_, h = 0.5 * dt_, alpha = local_damping_;
  for (std::int64_t s = 0; s < count; ++s) {
    // Half kick and drift (velocity Verlet), and the largest move since the last list build.
    double m2 = 0;
#pragma omp parallel if (n >= kParallelMin) reduction(max : m2)
    {
      const SlabRun own = thread_slabs(omp_get_thread_num(), omp_get_num_threads());
      for (std::int32_t row = slab_start_[own.first]; row < slab_start_[own.last]; ++row) {
        const std::size_t i = std::size_t(slab_rows_[row]);
        if (!p_.fixed[i]) {
          const double im = inv_mass_[i], ii = inv_inertia_[i];
          p_.vx[i] += h * im * damped(p_.fx[i], p_.vx[i], alpha);
          p_.vy[i] += h * im * damped(p_.fy[i], p_.vy[i], alpha);
          p_.vz[i] += h * im * damped(p_.fz[i], p_.vz[i], alpha);
          p_.wx[i] += h * ii * damped(p_.tx[i], p_.wx[i], alpha);
          p_.wy[i] += h * ii * damped(p_.ty[i], p_.wy[i], alpha);
          p_.wz[i] += h * ii * damped(p_.tz[i], p_.wz[i], alpha);
        }
        p_.x[i] += dt * p_.vx[i];
        p_.y[i] += dt * p_.vy[i];
        p_.z[i] += dt * p_.vz[i];
        const double dx = p_.x[i] - xr_[i], dy = p_.y[i] - yr_[i], dz = p_.z[i] - zr_[i];
        m2 = std::max(m2, dx * dx + dy * dy + dz * dz);
      }
    }
    for (std::size_t w = 0; w < walls_.size(); ++w) wall_offset_[w] += dt * walls_[w].velocity;
    for (std::size_t k = 0; k < meshes_.size(); ++k) mesh_offset_[k] += dt * meshes_[k].velocity;
    ++step_;
    time_ = double(step_) * dt;  // no drift from summing dt
    // Rebuild when an entry could be missing: two spheres that each moved half the pairs'
    // skin, or a sphere and a wall or mesh that together moved the boundary skin.
    const double moved = std::sqrt(m2);
    if (2 * moved >= skin_ || moved + boundary_displacement() >= boundary_skin_) rebuild();
    compute_forces(dt, h);
  }
}

// ---------------------------------------------------------------- diagnostics

double World::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.fixed[i]) continue;
    e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    e += 0.5 * p_.inertia[i] * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  }
  return e;
}

double World::potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (!p_.fixed[i]) e -= p_.mass[i] * dot(gravity_, Vec3{p_.x[i], p_.y[i], p_.z[i]});
  return e;
}

double World::elastic_energy() const {
  double e = 0;
  const int ts = table_size_;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec3 xi{p_.x[i], p_.y[i], p_.z[i]};
    for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
      const std::int32_t j = nbr_j_[k];
      if (!has_contact_[p_.material[i] * ts + p_.material[j]]) continue;
      const auto& c = contact_table_[p_.material[i] * ts + p_.material[j]];
      const double ov = p_.radius[i] + p_.radius[j] - norm(Vec3{p_.x[j], p_.y[j], p_.z[j]} - xi);
      if (ov > 0) e += 0.5 * c.contact_normal_stiffness_n_per_m * ov * ov;
      if (c.contact_shear_stiffness_n_per_m > 0) e += 0.5 * norm2(pair_shear_[k]) / c.contact_shear_stiffness_n_per_m;
    }
    for (std::int32_t q = wall_start_[i]; q < wall_start_[i + 1]; ++q) {
      const Wall& w = walls_[wall_idx_[q]];
      if (!has_contact_[p_.material[i] * ts + w.material]) continue;
      const auto& c = contact_table_[p_.material[i] * ts + w.material];
      WallTouch t;
      if (touch_wall(w, wall_offset_[wall_idx_[q]], xi, p_.radius[i], t)) {
        const double ov = p_.radius[i] - t.distance;
        e += 0.5 * c.contact_normal_stiffness_n_per_m * ov * ov;
      }
      if (c.contact_shear_stiffness_n_per_m > 0) e += 0.5 * norm2(wall_shear_[q]) / c.contact_shear_stiffness_n_per_m;
    }
  }
  for (const std::int32_t b : bond_slot_) {  // in the order added, so the sum does not depend on the sort
    if (bonds_.state[b]) continue;
    const auto& m = bond_table_[p_.material[bonds_.i[b]] * ts + p_.material[bonds_.j[b]]];
    const auto& g = bonds_.geom[b];
    const auto& s = bonds_.forces[b];
    const double kn = m.normal_stiffness_pa_per_m, ks = m.shear_stiffness_pa_per_m;
    if (kn > 0) e += 0.5 * s.normal_force * s.normal_force / (kn * g.area) + 0.5 * norm2(s.bending_moment) / (kn * g.inertia);
    if (ks > 0) e += 0.5 * norm2(s.shear_force) / (ks * g.area) + 0.5 * s.twist_moment * s.twist_moment / (ks * g.polar);
  }
  return e;
}

Vec3 World::momentum() const {
  Vec3 p{};
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (!p_.fixed[i]) p += p_.mass[i] * Vec3{p_.vx[i], p_.vy[i], p_.vz[i]};
  return p;
}

}  // namespace furrow::simlink
