// World checkpoint: every array the next step reads, written verbatim, so that
// load_checkpoint + step(n) gives bit-for-bit the same state as the run that wrote it.
#include <algorithm>
#include <cstring>
#include <numeric>
#include <type_traits>

#include "furrow/common/error.hpp"
#include "furrow/simlink/world.hpp"
#include "furrow/store/h5.hpp"

namespace furrow::simlink {

namespace {

constexpr std::int64_t kCheckpointVersion = 1;

// Plain structs of doubles (Vec3, BondForces...) go to HDF5 as flat double arrays; the
// sizes are static-asserted so that a layout change is caught at compile time.
template <class T>
std::vector<double> flat(const std::vector<T>& v) {
  static_assert(sizeof(T) % sizeof(double) == 0);
  std::vector<double> out(v.size() * (sizeof(T) / sizeof(double)));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size() * sizeof(double));
  return out;
}
template <class T>
std::vector<T> unflat(const std::vector<double>& d, const std::string& what) {
  constexpr std::size_t k = sizeof(T) / sizeof(double);
  if (d.size() % k != 0) throw Error("checkpoint: dataset '" + what + "' has a bad size");
  std::vector<T> out(d.size() / k);
  if (!out.empty()) std::memcpy(static_cast<void*>(out.data()), d.data(), d.size() * sizeof(double));
  return out;
}

}  // namespace

void World::save_checkpoint(const h5::Group& g) const {
  if (!prepared_) throw Error("checkpoint: the world has not been stepped or prepared yet");
  static_assert(sizeof(BondForces) == 8 * sizeof(double));
  static_assert(sizeof(BondGeometry) == 7 * sizeof(double));
  static_assert(sizeof(BoundaryLoad) == 6 * sizeof(double));
  g.set_attr("checkpoint_version", kCheckpointVersion);
  g.set_attr("time_s", time_);
  g.set_attr("step", std::int64_t(step_));
  g.set_attr("time_step_s", dt_);
  g.set_attr("skin_m", skin_);
  g.set_attr("boundary_skin_m", boundary_skin_);
  g.set_attr("rebuilds", std::int64_t(rebuilds_));
  g.set_attr("walls", std::int64_t(walls_.size()));
  g.set_attr("meshes", std::int64_t(meshes_.size()));
  g.set_attr("triangles", std::int64_t(tris_.size()));
  g.set_attr("materials", std::int64_t(materials_.size()));
  g.set_attr("sphere_contacts", std::int64_t(n_pair_contacts_));
  g.set_attr("boundary_contacts", std::int64_t(n_boundary_contacts_));
  g.set_attr("bonds_intact", std::int64_t(bond_counts_.intact));
  g.set_attr("bonds_broken_tensile", std::int64_t(bond_counts_.broken_tensile));
  g.set_attr("bonds_broken_shear", std::int64_t(bond_counts_.broken_shear));

  const auto P = g.create_group("particles");
  P.write("id", p_.id);
  const std::pair<const char*, const std::vector<double>*> cols[] = {
      {"x", &p_.x}, {"y", &p_.y}, {"z", &p_.z}, {"vx", &p_.vx}, {"vy", &p_.vy}, {"vz", &p_.vz},
      {"wx", &p_.wx}, {"wy", &p_.wy}, {"wz", &p_.wz}, {"fx", &p_.fx}, {"fy", &p_.fy}, {"fz", &p_.fz},
      {"tx", &p_.tx}, {"ty", &p_.ty}, {"tz", &p_.tz}, {"radius", &p_.radius}, {"mass", &p_.mass},
      {"inertia", &p_.inertia}, {"xr", &xr_}, {"yr", &yr_}, {"zr", &zr_}};
  for (const auto& [name, v] : cols) P.write(name, *v);
  P.write("material", p_.material);
  P.write("fixed", p_.fixed);
  P.write("resting", rest_);  // resting regions: the next step reads who rests and for how long
  P.write("quiet_steps", rest_count_);
  P.write("anchor_x", anchor_x_);
  P.write("anchor_y", anchor_y_);
  P.write("anchor_z", anchor_z_);

  const auto N = g.create_group("neighbours");
  N.write("start", nbr_start_);
  N.write("j", nbr_j_);
  N.write("shear", flat(pair_shear_));

  const auto B = g.create_group("bonds");
  // In the order the bonds were added (the storage order is a cache layout, re-derived on load).
  const auto added = [&](const auto& v) {
    std::remove_const_t<std::remove_reference_t<decltype(v)>> out;
    out.reserve(v.size());
    for (const std::int32_t b : bond_slot_) out.push_back(v[b]);
    return out;
  };
  B.write("i", added(bonds_.i));
  B.write("j", added(bonds_.j));
  B.write("geometry", flat(added(bonds_.geom)));
  B.write("forces", flat(added(bonds_.forces)));
  B.write("state", added(bonds_.state));

  const auto W = g.create_group("walls");
  W.write("offset", flat(wall_offset_));
  W.write("offset_ref", flat(wall_offset_ref_));
  W.write("load", flat(wall_load_));
  W.write("start", wall_start_);
  W.write("index", wall_idx_);
  W.write("shear", flat(wall_shear_));

  const auto M = g.create_group("meshes");
  M.write("offset", flat(mesh_offset_));
  M.write("offset_ref", flat(mesh_offset_ref_));
  M.write("load", flat(mesh_load_));
  M.write("start", mp_start_);
  M.write("mesh", mp_mesh_);
  M.write("tri_begin", mp_tri_begin_);
  M.write("tri_end", mp_tri_end_);
  M.write("candidates", cand_tri_);
  std::vector<double> slots;
  std::vector<std::uint8_t> used;
  for (const auto& s : mp_slots_) {
    for (double v : {s.normal.x, s.normal.y, s.normal.z, s.shear.x, s.shear.y, s.shear.z}) slots.push_back(v);
    used.push_back(s.used);
  }
  M.write("slots", slots);
  M.write("slot_used", used);
}

void World::load_checkpoint(const h5::Group& g) {
  const auto where = g.where();
  if (g.attr_int("checkpoint_version") != kCheckpointVersion)
    throw Error(where + ": checkpoint version " + std::to_string(g.attr_int("checkpoint_version")) +
                " is not supported (expected " + std::to_string(kCheckpointVersion) + ")");
  auto expect = [&](const char* what, std::int64_t have) {
    const auto v = g.attr_int(what);
    if (v != have)
      throw Error(where + ": checkpoint has " + std::to_string(v) + " " + what + " but the scene has " +
                  std::to_string(have) + "; a restart needs the scene that wrote it");
  };
  expect("walls", std::int64_t(walls_.size()));
  expect("meshes", std::int64_t(meshes_.size()));
  expect("triangles", std::int64_t(tris_.size()));
  expect("materials", std::int64_t(materials_.size()));

  time_ = g.attr_double("time_s");
  step_ = g.attr_int("step");
  dt_ = g.attr_double("time_step_s");
  skin_ = g.attr_double("skin_m");
  boundary_skin_ = g.has_attr("boundary_skin_m") ? g.attr_double("boundary_skin_m") : skin_;
  rebuilds_ = std::size_t(g.attr_int("rebuilds"));
  n_pair_contacts_ = std::size_t(g.attr_int("sphere_contacts"));
  n_boundary_contacts_ = std::size_t(g.attr_int("boundary_contacts"));
  bond_counts_.intact = std::size_t(g.attr_int("bonds_intact"));
  bond_counts_.broken_tensile = std::size_t(g.attr_int("bonds_broken_tensile"));
  bond_counts_.broken_shear = std::size_t(g.attr_int("bonds_broken_shear"));
  load_particles(g);
  load_neighbours(g);
  load_bonds(g);
  load_boundaries(g);
  build_slabs();  // derived from the reference positions, exactly as when the lists were built
  prepared_ = true;
}

void World::load_particles(const h5::Group& g) {
  const auto where = g.where();
  const auto P = g.open_group("particles");
  p_.id = P.read_int64("id");
  const std::size_t n = p_.id.size();
  const std::pair<const char*, std::vector<double>*> cols[] = {
      {"x", &p_.x}, {"y", &p_.y}, {"z", &p_.z}, {"vx", &p_.vx}, {"vy", &p_.vy}, {"vz", &p_.vz},
      {"wx", &p_.wx}, {"wy", &p_.wy}, {"wz", &p_.wz}, {"fx", &p_.fx}, {"fy", &p_.fy}, {"fz", &p_.fz},
      {"tx", &p_.tx}, {"ty", &p_.ty}, {"tz", &p_.tz}, {"radius", &p_.radius}, {"mass", &p_.mass},
      {"inertia", &p_.inertia}, {"xr", &xr_}, {"yr", &yr_}, {"zr", &zr_}};
  for (const auto& [name, v] : cols) {
    *v = P.read_doubles(name);
    if (v->size() != n) throw Error(where + "/particles/" + name + ": wrong length");
  }
  p_.material = P.read_int32("material");
  p_.fixed = P.read_uint8("fixed");
  if (p_.material.size() != n || p_.fixed.size() != n) throw Error(where + "/particles: wrong length");
  // Checkpoints written before resting regions existed have no such arrays: nothing rested.
  rest_ = P.exists("resting") ? P.read_uint8("resting") : std::vector<std::uint8_t>(n, 0);
  rest_count_ = P.exists("quiet_steps") ? P.read_int32("quiet_steps") : std::vector<std::int32_t>(n, 0);
  if (P.exists("anchor_x")) {
    anchor_x_ = P.read_doubles("anchor_x");
    anchor_y_ = P.read_doubles("anchor_y");
    anchor_z_ = P.read_doubles("anchor_z");
  } else {
    anchor_x_ = p_.x; anchor_y_ = p_.y; anchor_z_ = p_.z;
  }
  if (rest_.size() != n || rest_count_.size() != n || anchor_x_.size() != n || anchor_y_.size() != n ||
      anchor_z_.size() != n)
    throw Error(where + "/particles/resting: wrong length");
  n_resting_ = std::size_t(std::count_if(rest_.begin(), rest_.end(), [](std::uint8_t r) { return r != 0; }));
  rest_dirty_ = true;
  inv_mass_.resize(n);
  inv_inertia_.resize(n);
  index_of_id_.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.id[i] < 0 || std::size_t(p_.id[i]) >= n || p_.material[i] < 0 ||
        p_.material[i] >= std::int32_t(materials_.size()))
      throw Error(where + "/particles: bad id or material at row " + std::to_string(i));
    index_of_id_[p_.id[i]] = std::int64_t(i);
    inv_mass_[i] = p_.fixed[i] ? 0.0 : 1.0 / p_.mass[i];
    inv_inertia_[i] = p_.fixed[i] ? 0.0 : 1.0 / p_.inertia[i];
  }
}

void World::load_neighbours(const h5::Group& g) {
  const auto where = g.where();
  const std::size_t n = p_.id.size();
  const auto N = g.open_group("neighbours");
  nbr_start_ = N.read_int32("start");
  nbr_j_ = N.read_int32("j");
  pair_shear_ = unflat<Vec3>(N.read_doubles("shear"), "neighbours/shear");
  if (nbr_start_.size() != n + 1 || pair_shear_.size() != nbr_j_.size())
    throw Error(where + "/neighbours: inconsistent sizes");
  for (auto j : nbr_j_)
    if (j < 0 || std::size_t(j) >= n) throw Error(where + "/neighbours: partner index out of range");
  refresh_pair_damping();  // derived from the masses and models, so not stored
}

void World::load_bonds(const h5::Group& g) {
  const auto B = g.open_group("bonds");
  bonds_.i = B.read_int32("i");
  bonds_.j = B.read_int32("j");
  bonds_.geom = unflat<BondGeometry>(B.read_doubles("geometry"), "bonds/geometry");
  bonds_.forces = unflat<BondForces>(B.read_doubles("forces"), "bonds/forces");
  bonds_.state = B.read_uint8("state");
  bonds_.rupture_gap.clear();  // derived: recomputed from what was just read
  bonds_.serial.resize(bonds_.i.size());
  std::iota(bonds_.serial.begin(), bonds_.serial.end(), 0);
  bond_slot_ = bonds_.serial;
  bonds_unsorted_ = true;
  rebuild_bond_rows();
}

void World::load_boundaries(const h5::Group& g) {
  const auto where = g.where();
  const auto W = g.open_group("walls");
  wall_offset_ = unflat<Vec3>(W.read_doubles("offset"), "walls/offset");
  wall_offset_ref_ = unflat<Vec3>(W.read_doubles("offset_ref"), "walls/offset_ref");
  wall_load_ = unflat<BoundaryLoad>(W.read_doubles("load"), "walls/load");
  wall_start_ = W.read_int32("start");
  wall_idx_ = W.read_int32("index");
  wall_shear_ = unflat<Vec3>(W.read_doubles("shear"), "walls/shear");
  wall_out_.assign(wall_idx_.size(), BoundaryLoad{});

  const auto M = g.open_group("meshes");
  mesh_offset_ = unflat<Vec3>(M.read_doubles("offset"), "meshes/offset");
  mesh_offset_ref_ = unflat<Vec3>(M.read_doubles("offset_ref"), "meshes/offset_ref");
  mesh_load_ = unflat<BoundaryLoad>(M.read_doubles("load"), "meshes/load");
  mp_start_ = M.read_int32("start");
  mp_mesh_ = M.read_int32("mesh");
  mp_tri_begin_ = M.read_int32("tri_begin");
  mp_tri_end_ = M.read_int32("tri_end");
  cand_tri_ = M.read_int32("candidates");
  const auto slots = M.read_doubles("slots");
  const auto used = M.read_uint8("slot_used");
  if (slots.size() != used.size() * 6 || used.size() != mp_mesh_.size() * kMeshSlots)
    throw Error(where + "/meshes: inconsistent slot sizes");
  mp_slots_.resize(used.size());
  for (std::size_t k = 0; k < used.size(); ++k)
    mp_slots_[k] = {{slots[6 * k], slots[6 * k + 1], slots[6 * k + 2]},
                    {slots[6 * k + 3], slots[6 * k + 4], slots[6 * k + 5]},
                    used[k]};
  mp_out_.assign(mp_mesh_.size(), BoundaryLoad{});
}

}  // namespace furrow::simlink
