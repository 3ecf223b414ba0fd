#pragma once
// The world's spheres as a structure of arrays, in the world's current (spatially sorted) order,
// with the map from each sphere's id to its row.
#include <cstdint>
#include <string>
#include <vector>

#include "furrow/dem/vec3.hpp"

namespace furrow::simlink {

struct SphereSpec {
  Vec3 position, velocity, angular_velocity;
  double radius = 0;
  int material = 0;
  bool fixed = false;  // kinematic: moves with its given velocities, feels no force
};

// One sphere's state, as World::sphere(id) reports it.
struct SphereState {
  Vec3 position, velocity, angular_velocity, force, torque;
  double radius = 0, mass = 0;
};

struct Particles {
  std::vector<std::int64_t> id;
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> radius, mass, inertia;
  // 1 / mass and 1 / inertia, 0 for a fixed (kinematic) sphere.
  std::vector<double> inv_mass, inv_inertia;
  std::vector<std::int32_t> material;
  std::vector<std::uint8_t> fixed;
  // Row of the sphere with id k (ids are 0, 1, 2, ... in the order added).
  std::vector<std::int64_t> row_of_id;

  std::size_t size() const { return id.size(); }
  // The row of the sphere with this id; an error if there is none.
  std::size_t row(std::int64_t sphere_id) const;
  // Appends a sphere of the given mass and moment of inertia; returns its id.
  std::int64_t add(const SphereSpec& s, double mass, double inertia);
  // Reorders every column: row k becomes the old row order[k].
  void permute(const std::vector<std::int32_t>& order);
  // Remakes row_of_id, inv_mass and inv_inertia from the other columns (after a checkpoint is
  // read), checking each row's id and material (`where` names the checkpoint group).
  void derive(const std::string& where, int materials);
  SphereState state(std::size_t row) const;
};

}  // namespace furrow::simlink
