#pragma once
// The DEM world: spheres (structure of arrays), parallel bonds, walls and moving triangle
// meshes, advanced by velocity Verlet. Build it in code or from a scene (scene.hpp).
//
// Determinism: every force is first written per pair / per bond into its own slot, then each
// particle sums its slots in a fixed order. The result does not depend on the thread count at
// all, and a checkpoint holds every array the next step reads, so a restart continues
// bit-identically.
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "furrow/simlink/contact.hpp"
#include "furrow/simlink/geometry.hpp"
#include "furrow/simlink/vec3.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

struct CellGrid;  // src/world_internal.hpp

struct Material {
  std::string name;
  double density_kg_per_m3 = 0;
};

struct SphereSpec {
  Vec3 position, velocity, angular_velocity;
  double radius = 0;
  int material = 0;
  bool fixed = false;  // kinematic: moves with its given velocities, feels no force
};

// Particle state, one vector per component, in the world's current (spatially sorted) order.
struct Particles {
  std::vector<std::int64_t> id;
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> radius, mass, inertia;
  std::vector<std::int32_t> material;
  std::vector<std::uint8_t> fixed;
  std::size_t size() const { return id.size(); }
};

// Total force and moment exerted by the particles on a wall or mesh (moment about the wall's
// point or the mesh's reference point, in its current position).
struct BoundaryLoad {
  Vec3 force, moment;
};

struct BondCounts {
  std::size_t intact = 0, broken_tensile = 0, broken_shear = 0;
};

// Resting regions (docs/dem-model.md, "Resting regions"): a sphere that stays within
// distance_m of one place for time_s is put to rest: velocities zeroed, position frozen, no
// integration, and no contact or bond evaluated between two resting spheres (their forces are
// held: frozen spheres would give the same ones). A displacement, not a speed: in a bonded bed
// every sphere rings at a few cm/s with micrometre amplitudes (each broken bond sends a wave),
// so no speed threshold separates the soil at rest from the soil that flows. A sphere wakes,
// with all of its contacts evaluated in that same step, when a listed or bonded neighbour is
// awake and wake_distance_m from its anchor (0: a quarter of distance_m), or when it has an
// entry with a moving wall or mesh (so it is awake before a moving tool can touch it). Off by
// default; with it off, nothing in the step changes.
struct RestingRule {
  bool enabled = false;
  double distance_m = 1e-4;
  double time_s = 0.01;
  double wake_distance_m = 0;
};

class World {
 public:
  // The contact law the pair, wall and mesh loops are instantiated with (linear_contact.hpp).
  using ContactLaw = LinearContactLaw;

  World();

  // ---- set-up (before the first step)
  int add_material(const Material& m);
  int material_index(const std::string& name) const;  // -1 if unknown
  const std::vector<Material>& materials() const { return materials_; }
  void set_contact(int mat_a, int mat_b, const LinearContact& c);
  void set_bond_model(int mat_a, int mat_b, const ParallelBondModel& b);
  const LinearContact* contact(int mat_a, int mat_b) const;
  const ParallelBondModel* bond_model(int mat_a, int mat_b) const;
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

  void set_gravity(Vec3 g) { gravity_ = g; }
  Vec3 gravity() const { return gravity_; }
  void set_time_step(double dt) { dt_ = dt; }
  double time_step() const { return dt_; }
  // Non-viscous (local) damping coefficient alpha for quasi-static settling; 0 = off.
  void set_local_damping(double alpha) { local_damping_ = alpha; }
  // Verlet skin of the sphere pairs; 0 (default) = 0.2 x smallest radius.
  void set_skin(double skin_m) { skin_user_ = skin_m; }
  double skin() const { return skin_; }
  // Skin of the sphere-wall and sphere-mesh entries; 0 (default) = the pairs' skin. A tool
  // moving at speed closes a small skin in a few steps; a wider one for the boundaries alone
  // keeps the pair lists short and rebuilds them less often.
  void set_boundary_skin(double skin_m) { boundary_skin_user_ = skin_m; }
  double boundary_skin() const { return boundary_skin_; }
  // Particles are re-sorted by cell every this many neighbour-list rebuilds (0 = never).
  void set_sort_interval(int rebuilds) { sort_interval_ = rebuilds; }

  // Largest stable step: sqrt(m_min / k_max) reduced for damping (docs/dem-model.md). The
  // bond models count once bonds exist, or already when `bonds_to_come` (bonds added later).
  double stable_time_step(bool bonds_to_come = false) const;

  // ---- running
  void step(std::int64_t n = 1);
  double time() const { return time_; }
  std::int64_t steps_done() const { return step_; }

  // ---- state, by particle id
  std::size_t num_particles() const { return p_.size(); }
  const Particles& particles() const { return p_; }
  std::size_t index_of(std::int64_t id) const;
  Vec3 position(std::int64_t id) const;
  Vec3 velocity(std::int64_t id) const;
  Vec3 angular_velocity(std::int64_t id) const;
  Vec3 force(std::int64_t id) const;
  Vec3 torque(std::int64_t id) const;
  double radius(std::int64_t id) const;
  double mass(std::int64_t id) const;
  void set_velocity(std::int64_t id, Vec3 v);
  void set_angular_velocity(std::int64_t id, Vec3 w);

  std::size_t num_walls() const { return walls_.size(); }
  const Wall& wall(int w) const { return walls_[w]; }
  Vec3 wall_offset(int w) const { return wall_offset_[w]; }
  const BoundaryLoad& wall_load(int w) const { return wall_load_[w]; }
  // A wall's prescribed velocity from now on (a servo-controlled wall of a soil test).
  void set_wall_velocity(int w, Vec3 v) { walls_[w].velocity = v; }
  std::size_t num_meshes() const { return meshes_.size(); }
  const TriangleMesh& mesh(int m) const { return meshes_[m]; }
  // A mesh's prescribed velocity from now on (e.g. a tool held still while the bed rests).
  void set_mesh_velocity(int m, Vec3 v) { meshes_[m].velocity = v; }
  Vec3 mesh_offset(int m) const { return mesh_offset_[m]; }
  const BoundaryLoad& mesh_load(int m) const { return mesh_load_[m]; }

  std::size_t num_bonds() const { return bonds_.i.size(); }
  BondCounts bond_counts() const { return bond_counts_; }
  // b is the bond's number in the order bonds were added (storage order follows the particles).
  BondState bond_state(std::size_t b) const { return BondState(bonds_.state[bond_slot_[b]]); }
  const BondForces& bond_forces(std::size_t b) const { return bonds_.forces[bond_slot_[b]]; }
  // The two spheres of bond b, as indices into the particle arrays in their order now.
  std::pair<std::int32_t, std::int32_t> bond_particles(std::size_t b) const {
    const auto s = std::size_t(bond_slot_[b]);
    return {bonds_.i[s], bonds_.j[s]};
  }

  // Resting regions (RestingRule): the rule applies from the next step on.
  void set_resting(const RestingRule& rule);
  const RestingRule& resting_rule() const { return rest_rule_; }
  std::size_t num_resting() const { return n_resting_; }
  bool is_resting(std::int64_t id) const { return rest_[index_of(id)] != 0; }
  // How many times spheres were put to rest and woken, since the world was made.
  std::size_t rest_events() const { return rest_events_; }
  std::size_t wake_events() const { return wake_events_; }

  // Contacts with a positive normal force at the last force evaluation (resting pairs not
  // evaluated are not counted).
  std::size_t num_sphere_contacts() const { return n_pair_contacts_; }
  std::size_t num_boundary_contacts() const { return n_boundary_contacts_; }
  std::size_t neighbour_rebuilds() const { return rebuilds_; }
  // Which bond kernel this process steps bonds with: "avx", "sse2" or "scalar" (same results).
  static const char* bond_kernel();

  double kinetic_energy() const;
  // Elastic energy stored in contact normal and shear springs and in bonds.
  double elastic_energy() const;
  // Gravitational potential energy, -sum m g.x.
  double potential_energy() const;
  Vec3 momentum() const;
  // Mean unbalanced force over mean weight of the free spheres, at the last force evaluation:
  // the settling criterion (1 = free fall, 0 = at rest).
  double unbalanced_force_ratio() const;

  // ---- checkpoint: every array the next step reads, so that load + step == step
  void save_checkpoint(const h5::Group& g) const;
  // The world must have been set up with the same materials, walls and meshes.
  void load_checkpoint(const h5::Group& g);

 private:
  // load_checkpoint's parts, in the order a restart needs them (checkpoint.cpp).
  void load_particles(const h5::Group& g);
  void load_neighbours(const h5::Group& g);
  void load_bonds(const h5::Group& g);
  void load_boundaries(const h5::Group& g);
  void prepare();
  void rebuild();
  void apply_permutation(const std::vector<std::int32_t>& order);

  // The neighbour build (neighbours.cpp): sphere pairs within the skin, their histories carried
  // over from the old list (perm_old maps new indices to old), wall entries, mesh entries.
  void build_neighbours(const std::vector<std::int64_t>& perm_old);
  void build_pair_list(const CellGrid& g);
  void carry_pair_history(const std::vector<std::int32_t>& old_start, const std::vector<std::int32_t>& old_j,
                          const std::vector<ContactLaw::History>& old_history, const std::vector<std::int64_t>& perm_old);
  void build_wall_entries(const std::vector<std::int64_t>& perm_old);
  void build_mesh_entries(const CellGrid& g, double rmax, const std::vector<std::int64_t>& perm_old);
  void group_mesh_entries(const std::vector<std::pair<std::int32_t, std::int32_t>>& candidates);

  // The force evaluation (forces.cpp), in passes. dt scales the incremental parts (shear
  // springs, bonds) of this evaluation; kick_h > 0 also applies the closing half kick.
  struct ForceTally {
    std::size_t pair_contacts = 0, boundary_contacts = 0, broke_tensile = 0, broke_shear = 0;
  };
  void compute_forces(double dt, double kick_h);
  // Resting regions, before the forces of a step: wakes the resting spheres next to anything
  // moving, then (when the resting set changed) marks the rows with nothing to evaluate and
  // filters the bonds between two resting spheres out of the step (forces.cpp).
  void wake_resting();
  void wake(std::size_t index);  // one sphere, by index
  void refresh_resting_rows();
  void pair_and_slab_bond_forces(double dt, ForceTally& tally);   // pass 1, in slab colours
  void leftover_bond_forces(ForceTally& tally);  // pass 2, serially, with pass 1's bond batch
  void particle_forces_and_kick(double dt, double kick_h, ForceTally& tally);  // pass 3
  void sum_boundary_loads();                                      // pass 4
  // One sphere as the boundary contacts see it.
  struct SphereAt {
    Vec3 x, v, w;
    double r = 0, m_eff = 0;
    int material = 0;
  };
  template <class Law>
  std::size_t add_wall_contacts(std::size_t i, const SphereAt& s, double dt, Vec3& f, Vec3& t);
  template <class Law>
  std::size_t add_mesh_contacts(std::int32_t entry, const SphereAt& s, double dt, Vec3& f, Vec3& t);
  void rebuild_bond_rows();
  // A bond's constants (stiffnesses by its model's rule, rim factors, strengths): the stored
  // ones once rebuild_bond_rows has made them, else made now (bond_constants_of).
  BondStiffness bond_constants(std::size_t storage_index) const;
  BondStiffness bond_constants_of(std::size_t storage_index) const;
  void sort_bonds_by_owner();
  void add_bond_no_rows(std::int64_t id_a, std::int64_t id_b);
  double boundary_displacement() const;

  std::vector<Material> materials_;
  std::vector<ContactLaw::Params> contact_table_;
  std::vector<std::uint8_t> has_contact_;
  std::vector<ParallelBondModel> bond_table_;
  std::vector<std::uint8_t> has_bond_;
  int table_size_ = 0;
  void grow_tables(int n);

  Particles p_;
  std::vector<double> inv_mass_, inv_inertia_;
  // Resting regions: per particle, at rest (1) or not, its count of quiet steps (0: it has just
  // travelled distance_m from its anchor, the place its count started from) and the anchor.
  std::vector<std::uint8_t> rest_;
  std::vector<std::int32_t> rest_count_;
  std::vector<double> anchor_x_, anchor_y_, anchor_z_;
  RestingRule rest_rule_;
  std::size_t n_resting_ = 0, rest_events_ = 0, wake_events_ = 0;
  // The rows with nothing to evaluate and the bond filter (in Scratch) are out of date: the
  // resting set, the lists or the bond rows changed since they were made.
  bool rest_dirty_ = true;
  std::vector<double> xr_, yr_, zr_;  // positions at the last neighbour build
  std::vector<std::int64_t> index_of_id_;

  // Half neighbour list (j > i), CSR, with the contact law's history (the shear spring) per entry.
  std::vector<std::int32_t> nbr_start_, nbr_j_;
  std::vector<ContactLaw::History> pair_shear_;
  // The law's per-pair constants (dashpot coefficients, which depend only on the pair's masses
  // and model), so the pair loop does not take a division and two square roots per contact.
  std::vector<ContactLaw::Damping> pair_damp_;
  void refresh_pair_damping();
  // Slabs along the longest axis, at least one cutoff wide, so a listed pair spans at most two
  // neighbouring slabs: slabs three apart never share a particle and can add pair forces
  // straight into the particles' accumulators in parallel (three colours), race-free and in an
  // order that does not depend on the thread count.
  std::vector<std::int32_t> slab_start_{0}, slab_rows_;
  void build_slabs();
  // The run of slabs [first, last) that thread t of nt works on in every per-particle loop of a
  // step and in the pair loop (each colour's slabs within it), about n/nt particles: one thread
  // keeps touching the same particles, so their data stays in its core's cache (dynamic
  // scheduling would move half of it between cores every step). In the pair loop a thread that is done with its own slabs of a colour helps with
  // the others' (SlabClaim), so the load still balances.
  struct SlabRun {
    int first = 0, last = 0;
  };
  SlabRun thread_slabs(int t, int nt) const;
  // The axis (0, 1, 2 for x, y, z) along which the packing (list positions) is longest, with
  // its lowest coordinate and its length: the slabs cut it, and the sort keys it slowest.
  struct AxisExtent {
    int axis = 0;
    double low = 0, length = 0;
  };
  AxisExtent longest_axis() const;
  // Per-step scratch arrays (src/world_internal.hpp), behind a pointer so that the header does
  // not show them; a copy of the world gets fresh, empty ones.
  struct Scratch;
  class ScratchBox {
   public:
    ScratchBox();
    ~ScratchBox();
    ScratchBox(const ScratchBox&);
    ScratchBox& operator=(const ScratchBox&);
    Scratch* operator->() const { return p_.get(); }
    Scratch& operator*() const { return *p_; }

   private:
    std::unique_ptr<Scratch> p_;
  };
  ScratchBox scratch_;

  // Bonds.
  struct Bonds {
    std::vector<std::int32_t> i, j;  // current particle indices
    std::vector<BondGeometry> geom;
    std::vector<BondForces> forces;
    std::vector<std::uint8_t> state;
    // Surface gap at which each bond's liquid bridge ruptures (infinite without rupture);
    // derived from the radii, masses, bond list and models, so never checkpointed.
    std::vector<double> rupture_gap;
    std::vector<BondStiffness> stiffness;  // derived like rupture_gap (the bond loop's constants)
    std::vector<std::int32_t> serial;  // order in which each stored bond was added
  } bonds_;
  // Storage index of the bond added serial-th. Bonds are stored sorted by their particle i (then
  // serial) so that the bond loop, which walks the particles in memory order, reads them in
  // sequence; they are re-sorted whenever the particles are (a flag says when).
  std::vector<std::int32_t> bond_slot_;
  bool bonds_unsorted_ = false;
  // Bonds grouped by their particle i (in bond order), computed in the same slab colours as the
  // pairs; bonds stretched across more than one slab boundary are done serially afterwards.
  std::vector<std::int32_t> bond_own_start_, bond_own_, bond_leftover_;
  // The bonds owned by each slab's particles (storage indices, in the slab's row order): a slab
  // steps its bonds just before its pairs, so their results are still in cache when added.
  std::vector<std::int32_t> slab_bond_start_, slab_bonds_;
  std::vector<std::int32_t> slab_of_;
  BondCounts bond_counts_;

  // Walls: candidate entries per particle (CSR), shear history and load output per entry.
  std::vector<Wall> walls_;
  std::vector<Vec3> wall_offset_, wall_offset_ref_;
  std::vector<BoundaryLoad> wall_load_;
  std::vector<std::int32_t> wall_start_, wall_idx_;
  std::vector<Vec3> wall_shear_;
  std::vector<BoundaryLoad> wall_out_;

  // Meshes: all triangles in one array; per particle, entries (particle, mesh) each with a range
  // of candidate triangles and a few history slots (several contacts with one mesh can coexist
  // in a concave corner).
  static constexpr int kMeshSlots = 4;
  struct MeshSlot {
    Vec3 normal, shear;
    std::uint8_t used = 0;
  };
  std::vector<TriangleMesh> meshes_;
  std::vector<Vec3> mesh_offset_, mesh_offset_ref_;
  std::vector<BoundaryLoad> mesh_load_;
  std::vector<Triangle> tris_;
  std::vector<std::int32_t> tri_mesh_;
  std::vector<Vec3> tri_normal_;
  std::vector<std::int32_t> mp_start_, mp_mesh_, mp_tri_begin_, mp_tri_end_, cand_tri_;
  std::vector<MeshSlot> mp_slots_;  // kMeshSlots per mesh entry
  std::vector<BoundaryLoad> mp_out_;

  Vec3 gravity_;
  double dt_ = 0;
  double local_damping_ = 0;
  double skin_user_ = 0, skin_ = 0;
  double boundary_skin_user_ = 0, boundary_skin_ = 0;
  int sort_interval_ = 20;
  double time_ = 0;
  std::int64_t step_ = 0;
  std::size_t rebuilds_ = 0;
  bool prepared_ = false;
  std::size_t n_pair_contacts_ = 0, n_boundary_contacts_ = 0;
};

}  // namespace furrow::simlink
