// World checkpoint: every array the next step reads, written verbatim, so that
// load_checkpoint + step(n) gives bit-for-bit the same state as the run that wrote it. The world
// writes its own attributes and the particle columns; each part writes and reads its own group
// (docs/dem-model.md, "Checkpoints").
#include <algorithm>

#include "furrow/common/error.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

namespace {

constexpr std::int64_t kCheckpointVersion = 1;

}  // namespace

void World::save_checkpoint(const h5::Group& g) const {
  if (!prepared_) throw Error("checkpoint: the world has not been stepped or prepared yet");
  g.set_attr("checkpoint_version", kCheckpointVersion);
  g.set_attr("time_s", clock_.time);
  g.set_attr("step", std::int64_t(clock_.step));
  g.set_attr("time_step_s", settings_.dt);
  g.set_attr("materials", std::int64_t(materials_.size()));
  g.set_attr("sphere_contacts", std::int64_t(contacts_.spheres));
  g.set_attr("boundary_contacts", std::int64_t(contacts_.boundaries));

  const auto P = g.create_group("particles");
  P.write("id", p_.id);
  const std::pair<const char*, const std::vector<double>*> cols[] = {
      {"x", &p_.x}, {"y", &p_.y}, {"z", &p_.z}, {"vx", &p_.vx}, {"vy", &p_.vy}, {"vz", &p_.vz},
      {"wx", &p_.wx}, {"wy", &p_.wy}, {"wz", &p_.wz}, {"fx", &p_.fx}, {"fy", &p_.fy}, {"fz", &p_.fz},
      {"tx", &p_.tx}, {"ty", &p_.ty}, {"tz", &p_.tz}, {"radius", &p_.radius}, {"mass", &p_.mass},
      {"inertia", &p_.inertia}};
  for (const auto& [name, v] : cols) P.write(name, *v);
  P.write("material", p_.material);
  P.write("fixed", p_.fixed);
  resting_.save(P);
  nbrs_.save(g, P);
  bonds_.save(g);
  bounds_.save(g);
  window_.save(g);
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
  expect("walls", std::int64_t(bounds_.num_walls()));
  expect("meshes", std::int64_t(bounds_.num_meshes()));
  expect("triangles", std::int64_t(bounds_.meshes.tris.size()));
  expect("materials", std::int64_t(materials_.size()));

  clock_.time = g.attr_double("time_s");
  clock_.step = g.attr_int("step");
  settings_.dt = g.attr_double("time_step_s");
  contacts_.spheres = std::size_t(g.attr_int("sphere_contacts"));
  contacts_.boundaries = std::size_t(g.attr_int("boundary_contacts"));
  bonds_.load_counts(g);
  // In the order a restart needs them: the particles, then what refers to them.
  load_particles(g);
  const auto P = g.open_group("particles");
  nbrs_.load(g, P, p_, materials_);
  bonds_.load(g, p_, materials_, slabs_);
  bounds_.load(g);
  window_.load(g);
  // Derived from the reference positions, exactly as when the lists were built.
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  slabs_.build(nbrs_.xr(), nbrs_.yr(), nbrs_.zr(), 2 * rmax + nbrs_.skin());
  bonds_.rebuild_rows(p_, materials_, slabs_);
  resting_.mark_dirty();
  scratch_->filled_held.clear();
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
      {"inertia", &p_.inertia}};
  for (const auto& [name, v] : cols) {
    *v = P.read_doubles(name);
    if (v->size() != n) throw Error(where + "/particles/" + name + ": wrong length");
  }
  p_.material = P.read_int32("material");
  p_.fixed = P.read_uint8("fixed");
  if (p_.material.size() != n || p_.fixed.size() != n) throw Error(where + "/particles: wrong length");
  resting_.load(P, p_, where);
  p_.derive(where, materials_.size());
}

}  // namespace furrow::simlink
