#pragma once
// Particle snapshots in HDF5 with an XDMF index for ParaView (docs/scene-format.md), shared by
// `furrow dem run` (run.cpp) and `furrow sim` (subsoiler_sim.cpp). Each snapshot holds the
// spheres, every bond with its state (intact or how it broke, drawn as a line between its two
// spheres) and each mesh (the tool) where it is at that moment, so ParaView shows the tool
// moving through the bed and what broke where.
#include <filesystem>
#include <string>
#include <vector>

#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::simlink {

// What one snapshot holds, for its XDMF grid.
struct SnapshotEntry {
  double time_s = 0;
  std::size_t particles = 0, bonds = 0;
  std::vector<std::pair<std::string, std::size_t>> meshes;  // name, triangles
};

// Group `snaps`/NNNNNN: position (n x 3), velocity (n x 3), radius, id, bonds_broken (per
// sphere); bonds/particles (m x 2, indices into this snapshot's arrays), bonds/state (m: 0
// intact, 1 broken in tension, 2 in shear); mesh_K/vertices (3t x 3, where the mesh is now),
// mesh_K/triangles (t x 3) with attribute name. Attributes time_s, step.
SnapshotEntry write_snapshot(const h5::Group& snaps, std::size_t index, const World& w);
// A temporal collection of spatial collections (particles, bonds, each mesh) of the snapshots
// in h5name:/snapshots/NNNNNN.
void write_xdmf(const std::filesystem::path& xdmf, const std::string& h5name, const std::vector<SnapshotEntry>& snaps);

}  // namespace furrow::simlink
