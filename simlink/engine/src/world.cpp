#include "furrow/simlink/world.hpp"

// The world's set-up, its state by particle id, the step (velocity Verlet) and the diagnostics.
// The neighbour build is in neighbours.cpp, the force passes in forces.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "furrow/common/error.hpp"
#include "bond_lanes.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

World::World() = default;

World::ScratchBox::ScratchBox() : p_(std::make_unique<Scratch>()) {}
World::ScratchBox::~ScratchBox() = default;
World::ScratchBox::ScratchBox(const ScratchBox&) : p_(std::make_unique<Scratch>()) {}
World::ScratchBox& World::ScratchBox::operator=(const ScratchBox&) {
  p_ = std::make_unique<Scratch>();
  return *this;
}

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
  // Bonds whose stiffness follows the contact (the cemented rule) get it anew.
  bonds_.rupture_gap.clear();
  if (prepared_) rebuild_bond_rows();
}

void World::set_bond_model(int a, int b, const ParallelBondModel& m) {
  if (a < 0 || b < 0 || a >= table_size_ || b >= table_size_) throw Error("set_bond_model: bad material index");
  if (m.stiffness_from_contact && !has_contact_[a * table_size_ + b])
    throw Error("bond model for materials '" + materials_[a].name + "' and '" + materials_[b].name +
                "': stiffness_rule \"contact\" needs their contact set first");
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
  rest_.push_back(0);
  rest_count_.push_back(0);
  anchor_x_.push_back(s.position.x); anchor_y_.push_back(s.position.y); anchor_z_.push_back(s.position.z);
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

void World::add_bonds(const std::vector<std::int32_t>& ids_a, const std::vector<std::int32_t>& ids_b) {
  if (ids_a.size() != ids_b.size()) throw Error("add_bonds: two id lists of different lengths");
  for (std::size_t k = 0; k < ids_a.size(); ++k) add_bond_no_rows(ids_a[k], ids_b[k]);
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

double World::stable_time_step(bool bonds_to_come) const {
  double m_min = std::numeric_limits<double>::infinity(), r_max = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.fixed[i]) m_min = std::min(m_min, p_.mass[i]);
    r_max = std::max(r_max, p_.radius[i]);
  }
  double k = 0, beta = 0, kb = 0;
  for (int a = 0; a < table_size_ * table_size_; ++a) {
    if (has_contact_[a]) {
      k = std::max(k, ContactLaw::stiffness(contact_table_[a]));
      beta = std::max(beta, ContactLaw::damping_ratio(contact_table_[a]));
    }
    if (has_bond_[a] && (bonds_to_come || !bonds_.i.empty()))
      kb = std::max(kb, bond_table_[a].stiffness_from_contact ? ContactLaw::stiffness(contact_table_[a])
                                                              : parallel_bond_stiffness_bound(bond_table_[a], r_max));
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
  wake(i);  // a resting sphere given a velocity moves
  p_.vx[i] = v.x; p_.vy[i] = v.y; p_.vz[i] = v.z;
}
void World::set_angular_velocity(std::int64_t id, Vec3 w) {
  auto i = index_of(id);
  wake(i);
  p_.wx[i] = w.x; p_.wy[i] = w.y; p_.wz[i] = w.z;
}
void World::wake(std::size_t i) {
  if (!rest_[i]) return;
  rest_[i] = 0;
  rest_count_[i] = 1;  // awake, anchored where it rested: not "just travelled"
  --n_resting_;
  ++wake_events_;
  rest_dirty_ = true;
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
  permute(rest_, order);
  permute(rest_count_, order);
  permute(anchor_x_, order);
  permute(anchor_y_, order);
  permute(anchor_z_, order);
  rest_dirty_ = true;
  std::vector<std::int32_t> inverse(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) inverse[order[k]] = std::int32_t(k);
  for (std::size_t k = 0; k < p_.size(); ++k) index_of_id_[p_.id[k]] = std::int64_t(k);
  for (auto& b : bonds_.i) b = inverse[b];
  for (auto& b : bonds_.j) b = inverse[b];
  bonds_unsorted_ = true;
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
        if (!p_.fixed[i] && !rest_[i]) {  // a resting sphere's velocities are zero and stay so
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

void World::set_resting(const RestingRule& rule) {
  if (rule.enabled && !(rule.distance_m > 0 && rule.time_s > 0))
    throw Error("resting regions: distance_m and time_s must be > 0");
  if (rule.enabled && !(rule.wake_distance_m >= 0 && rule.wake_distance_m <= rule.distance_m))
    throw Error("resting regions: wake_distance_m must be in [0, distance_m] (0 = a quarter of it)");
  if (rule.enabled && !rest_rule_.enabled) {  // quiet counts start here, from where each sphere is
    std::fill(rest_count_.begin(), rest_count_.end(), 0);
    anchor_x_ = p_.x; anchor_y_ = p_.y; anchor_z_ = p_.z;
  }
  rest_rule_ = rule;
  if (!rule.enabled) {  // everything awake again: the step is the plain one
    for (std::size_t i = 0; i < rest_.size(); ++i)
      if (rest_[i]) ++wake_events_;
    std::fill(rest_.begin(), rest_.end(), std::uint8_t(0));
    std::fill(rest_count_.begin(), rest_count_.end(), 0);
    anchor_x_ = p_.x; anchor_y_ = p_.y; anchor_z_ = p_.z;
    n_resting_ = 0;
  }
  rest_dirty_ = true;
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
      if (ov > 0) e += ContactLaw::normal_energy(c, ov);
      e += ContactLaw::history_energy(c, pair_shear_[k]);
    }
    for (std::int32_t q = wall_start_[i]; q < wall_start_[i + 1]; ++q) {
      const Wall& w = walls_[wall_idx_[q]];
      if (!has_contact_[p_.material[i] * ts + w.material]) continue;
      const auto& c = contact_table_[p_.material[i] * ts + w.material];
      WallTouch t;
      if (touch_wall(w, wall_offset_[wall_idx_[q]], xi, p_.radius[i], t)) e += ContactLaw::normal_energy(c, p_.radius[i] - t.distance);
      e += ContactLaw::history_energy(c, wall_shear_[q]);
    }
  }
  for (const std::int32_t b : bond_slot_) {  // in the order added, so the sum does not depend on the sort
    if (bonds_.state[b]) continue;
    e += parallel_bond_energy(bond_constants(b), bonds_.forces[b]);
  }
  return e;
}

double World::unbalanced_force_ratio() const {
  double f = 0, mg = 0;
  const double g = norm(gravity_);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.fixed[i]) continue;
    f += std::sqrt(p_.fx[i] * p_.fx[i] + p_.fy[i] * p_.fy[i] + p_.fz[i] * p_.fz[i]);
    mg += p_.mass[i] * g;
  }
  return mg > 0 ? f / mg : 0;
}

Vec3 World::momentum() const {
  Vec3 p{};
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (!p_.fixed[i]) p += p_.mass[i] * Vec3{p_.vx[i], p_.vy[i], p_.vz[i]};
  return p;
}

}  // namespace furrow::simlink
