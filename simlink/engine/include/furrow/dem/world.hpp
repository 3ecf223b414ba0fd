#pragma once
// The DEM world: spheres (structure of arrays), parallel bonds, walls and moving triangle
// meshes, advanced by velocity Verlet. Build it in code or from a scene (scene.hpp).
//
// The world keeps the particles and the order of the force passes; its parts are objects with
// their own state and checkpoint groups: the material table (materials.hpp), the neighbour list
// (neighbour_list.hpp), the slabs the passes are scheduled by (slabs.hpp), the bond set
// (bond_set.hpp), the boundaries (boundaries.hpp), the resting regions (resting.hpp) and the
// active window (active_window.hpp).
//
// Determinism: every force is first written per pair / per bond into its own slot, then each
// particle sums its slots in a fixed order. The result does not depend on the thread count at
// all, and a checkpoint holds every array the next step reads, so a restart continues
// bit-identically.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "furrow/dem/active_window.hpp"
#include "furrow/dem/bond_set.hpp"
#include "furrow/dem/boundaries.hpp"
#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/geometry.hpp"
#include "furrow/dem/materials.hpp"
#include "furrow/dem/neighbour_list.hpp"
#include "furrow/dem/parallel_bond.hpp"
#include "furrow/dem/particles.hpp"
#include "furrow/dem/resting.hpp"
#include "furrow/dem/slabs.hpp"
#include "furrow/dem/vec3.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

struct StepScratch;  // src/world_internal.hpp

class World {
 public:
  World();

  // ---- set-up (before the first step)
  int add_material(const Material& m);
  const MaterialTable& materials() const { return materials_; }
  void set_contact(int mat_a, int mat_b, const ContactLaw::Params& c);
  void set_bond_model(int mat_a, int mat_b, const ParallelBondModel& b);
  // Returns the new sphere's id (ids are 0, 1, 2, ... in the order added).
  std::int64_t add_sphere(const SphereSpec& s);
  int add_wall(const Wall& w);
  int add_mesh(const TriangleMesh& m);
  void add_bond(std::int64_t id_a, std::int64_t id_b);
  // Bonds the pairs (ids_a[k], ids_b[k]) at once (one rebuild of the bond rows, not one per bond).
  void add_bonds(const std::vector<std::int32_t>& ids_a, const std::vector<std::int32_t>& ids_b);
  // Bonds every pair whose surfaces are closer than gap_m (and whose materials have a bond
  // model); returns how many were made.
  std::size_t bond_all_within(double gap_m);

  void set_gravity(Vec3 g) { settings_.gravity = g; }
  Vec3 gravity() const { return settings_.gravity; }
  void set_time_step(double dt) { settings_.dt = dt; }
  double time_step() const { return settings_.dt; }
  // Non-viscous (local) damping coefficient alpha for quasi-static settling; 0 = off.
  void set_local_damping(double alpha) { settings_.local_damping = alpha; }
  // Verlet skin of the sphere pairs; 0 (default) = 0.2 x smallest radius (neighbours().skin()
  // once stepped).
  void set_skin(double skin_m) { settings_.skin = skin_m; }
  // Skin of the sphere-wall and sphere-mesh entries; 0 (default) = the pairs' skin. A tool
  // moving at speed closes a small skin in a few steps; a wider one for the boundaries alone
  // keeps the pair lists short and rebuilds them less often.
  void set_boundary_skin(double skin_m) { settings_.boundary_skin = skin_m; }
  // Particles are re-sorted by cell every this many neighbour-list rebuilds (0 = never).
  void set_sort_interval(int rebuilds) { settings_.sort_interval = rebuilds; }

  // Largest stable step: sqrt(m_min / k_max) reduced for damping (docs/dem-model.md). The
  // bond models count once bonds exist, or already when `bonds_to_come` (bonds added later).
  double stable_time_step(bool bonds_to_come = false) const;

  // ---- running
  void step(std::int64_t n = 1);
  double time() const { return clock_.time; }
  std::int64_t steps_done() const { return clock_.step; }

  // ---- state, by particle id
  std::size_t num_particles() const { return p_.size(); }
  const Particles& particles() const { return p_; }
  std::size_t index_of(std::int64_t id) const { return p_.row(id); }
  SphereState sphere(std::int64_t id) const { return p_.state(index_of(id)); }
  void set_velocity(std::int64_t id, Vec3 v);

  // ---- the parts
  const NeighbourList& neighbours() const { return nbrs_; }
  const BondSet& bonds() const { return bonds_; }
  const Boundaries& boundaries() const { return bounds_; }
  const Resting& resting() const { return resting_; }
  // A wall's prescribed velocity from now on (a servo-controlled wall of a soil test).
  void set_wall_velocity(int w, Vec3 v) { bounds_.walls.walls[std::size_t(w)].velocity = v; }
  // A mesh's prescribed velocity from now on (e.g. a tool held still while the bed rests).
  void set_mesh_velocity(int m, Vec3 v) { bounds_.meshes.meshes[std::size_t(m)].velocity = v; }
  // Resting regions (RestingRule): the rule applies from the next step on.
  void set_resting(const RestingRule& rule);
  // The active window (ActiveWindowRule): only the spheres near a moving mesh are integrated,
  // from the next step on. Exclusive with resting regions (both hold spheres in Resting's rows).
  void set_active_window(const ActiveWindowRule& rule);
  const ActiveWindow& active_window() const { return window_; }

  // Contacts with a positive normal force at the last force evaluation (resting pairs not
  // evaluated are not counted): between spheres, and of spheres with walls and meshes.
  struct Contacts {
    std::size_t spheres = 0, boundaries = 0;
  };
  const Contacts& contacts() const { return contacts_; }

  // ---- checkpoint: every array the next step reads, so that load + step == step
  void save_checkpoint(const h5::Group& g) const;
  // The world must have been set up with the same materials, walls and meshes.
  void load_checkpoint(const h5::Group& g);

 private:
  // The step's constants as set up; the skins are resolved into the neighbour list.
  struct Settings {
    Vec3 gravity;
    double dt = 0, local_damping = 0, skin = 0, boundary_skin = 0;
    int sort_interval = 20;
  };
  struct Clock {
    double time = 0;
    std::int64_t step = 0;
  };
  // The force evaluation (forces.cpp), in passes. dt scales the incremental parts (shear
  // springs, bonds) of this evaluation; kick_h > 0 also applies the closing half kick.
  struct ForceTally {
    std::size_t pair_contacts = 0, boundary_contacts = 0, broke_tensile = 0, broke_shear = 0;
  };

  void prepare();
  // A new neighbour list (neighbours.cpp): the particles re-sorted when due, then the sphere
  // pairs within the skin with their histories carried over from the old list, the slabs and
  // bond rows, and the wall and mesh entries.
  void rebuild();
  void load_particles(const h5::Group& g);

  void compute_forces(double dt, double kick_h);
  void pair_and_slab_bond_forces(double dt, ForceTally& tally);  // pass 1, in slab colours
  void leftover_bond_forces(ForceTally& tally);  // pass 2, serially, with pass 1's bond batch
  void particle_forces_and_kick(double dt, double kick_h, ForceTally& tally);  // pass 3
  // (pass 4: Boundaries::sum_loads)

  MaterialTable materials_;
  Particles p_;
  NeighbourList nbrs_;
  Slabs slabs_;
  BondSet bonds_;
  Boundaries bounds_;
  Resting resting_;
  ActiveWindow window_;
  Settings settings_;
  Contacts contacts_;
  Clock clock_;
  bool prepared_ = false;

  // Per-step scratch arrays (src/world_internal.hpp), behind a pointer so that the header does
  // not show them; a copy of the world gets fresh, empty ones.
  class ScratchBox {
   public:
    ScratchBox();
    ~ScratchBox();
    ScratchBox(const ScratchBox&);
    ScratchBox& operator=(const ScratchBox&);
    StepScratch* operator->() const { return p_.get(); }
    StepScratch& operator*() const { return *p_; }

   private:
    std::unique_ptr<StepScratch> p_;
  };
  ScratchBox scratch_;
};

// Diagnostics (world.cpp).
double kinetic_energy(const World& w);
// Elastic energy stored in contact normal and shear springs and in bonds.
double elastic_energy(const World& w);
// Gravitational potential energy, -sum m g.x.
double potential_energy(const World& w);
Vec3 momentum(const World& w);
// Mean unbalanced force over mean weight of the free spheres, at the last force evaluation:
// the settling criterion (1 = free fall, 0 = at rest).
double unbalanced_force_ratio(const World& w);

}  // namespace furrow::simlink
