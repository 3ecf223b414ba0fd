#pragma once
// The world's boundaries: planar walls and moving triangle meshes, each with how far it has moved
// (its offset), and per particle the candidate entries the force pass evaluates, with the
// contact law's history and the load each entry puts on its wall or mesh. Entries are made at
// each neighbour build for the particles within radius + the boundary skin. Checkpoint: the
// "walls" and "meshes" groups.
#include <cstdint>
#include <utility>
#include <vector>

#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/geometry.hpp"
#include "furrow/dem/particles.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

struct CellGrid;  // src/world_internal.hpp
class MaterialTable;

// Total force and moment exerted by the particles on a wall or mesh (moment about the wall's
// point or the mesh's reference point, in its current position).
struct BoundaryLoad {
  Vec3 force, moment;
};

// One sphere as the boundary contacts see it.
struct SphereAt {
  Vec3 x, v, w;
  double r = 0, m_eff = 0;
  int material = 0;
};

// Walls, and per particle their candidate entries (CSR) with history and load output per entry.
struct WallSet {
  std::vector<Wall> walls;
  std::vector<Vec3> offset, offset_ref;
  std::vector<BoundaryLoad> load;
  std::vector<std::int32_t> start, index;
  std::vector<ContactLaw::History> history;
  std::vector<BoundaryLoad> out;

  // Entries for the particles within radius + skin of a wall (at the list positions), with the
  // histories of the old entries (perm_old maps new rows to old).
  void build_entries(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                     const std::vector<double>& radius, double skin, const std::vector<std::int64_t>& perm_old);
};

// Meshes: all triangles in one array; per particle, entries (particle, mesh) each with a range of
// candidate triangles and a few history slots (several contacts with one mesh can coexist in a
// concave corner).
struct MeshSet {
  static constexpr int kSlots = 4;
  struct Slot {
    Vec3 normal;
    ContactLaw::History shear{};
    std::uint8_t used = 0;
  };
  std::vector<TriangleMesh> meshes;
  std::vector<Vec3> offset, offset_ref;
  std::vector<BoundaryLoad> load;
  std::vector<Triangle> tris;
  std::vector<std::int32_t> tri_mesh;
  std::vector<Vec3> tri_normal;
  std::vector<std::int32_t> start, mesh, tri_begin, tri_end, candidates;
  std::vector<Slot> slots;  // kSlots per entry
  std::vector<BoundaryLoad> out;

  // (particle, triangle) candidates from the cells each triangle's box covers, grouped into
  // entries, with the old entries' slots carried over.
  void build_entries(const CellGrid& g, const std::vector<double>& x, const std::vector<double>& y,
                     const std::vector<double>& z, const std::vector<double>& radius, double rmax, double skin,
                     const std::vector<std::int64_t>& perm_old);

 private:
  void group(const std::vector<std::pair<std::int32_t, std::int32_t>>& candidates, std::size_t n);
};

struct Boundaries {
  WallSet walls;
  MeshSet meshes;

  std::size_t num_walls() const { return walls.walls.size(); }
  const Wall& wall(int w) const { return walls.walls[std::size_t(w)]; }
  Vec3 wall_offset(int w) const { return walls.offset[std::size_t(w)]; }
  const BoundaryLoad& wall_load(int w) const { return walls.load[std::size_t(w)]; }
  std::size_t num_meshes() const { return meshes.meshes.size(); }
  const TriangleMesh& mesh(int m) const { return meshes.meshes[std::size_t(m)]; }
  Vec3 mesh_offset(int m) const { return meshes.offset[std::size_t(m)]; }
  const BoundaryLoad& mesh_load(int m) const { return meshes.load[std::size_t(m)]; }

  // Set-up: a wall (normal made unit, u and v orthonormal) or mesh of a known material.
  int add_wall(const Wall& w, int materials);
  int add_mesh(const TriangleMesh& m, int materials);
  // Moves every wall and mesh by its velocity over dt.
  void drift(double dt);
  // The largest move of a wall or mesh since the last entry build, and that build's mark.
  double displacement() const;
  void mark_reference();
  void clear_entries();
  // Whether any wall or mesh moves; whether one of row i's entries does.
  bool any_moving() const;
  bool touches_moving(std::size_t i) const;

  // The contacts of one sphere with its wall entries, and with one mesh entry: forces into f, t,
  // loads into the entries' outputs; return how many push. Generic in the law, no virtual call
  // (src/boundary_contacts.hpp).
  template <class Law>
  std::size_t add_wall_contacts(std::size_t i, const SphereAt& s, const MaterialTable& m, double dt, Vec3& f, Vec3& t);
  template <class Law>
  std::size_t add_mesh_contacts(std::int32_t entry, const SphereAt& s, const MaterialTable& m, double dt, Vec3& f,
                                Vec3& t);
  // The walls' and meshes' totals, serially in entry order.
  void sum_loads();
  // Adds into e the elastic energy stored in row i's wall contacts, entry by entry.
  void add_wall_energy(std::size_t i, const Particles& p, const MaterialTable& m, double& e) const;

  void save(const h5::Group& root) const;
  void load(const h5::Group& root);
};

}  // namespace furrow::simlink
