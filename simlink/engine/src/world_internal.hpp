#pragma once
// What the engine's units (world.cpp, neighbours.cpp, forces.cpp and the parts') share and the
// public headers need not show: the cell grid of the searches, the per-step scratch arrays, and
// small helpers.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "bond_lanes.hpp"
#include "furrow/dem/world.hpp"

namespace furrow::simlink {

// Below this many items a loop runs on one thread: waking the team costs more than the loop.
constexpr std::size_t kParallelMin = 2048;

// Uniform cells over the bounding box of a set of points, counting-sorted so that each cell
// lists its points in ascending index order (deterministic).
struct CellGrid {
  Vec3 lo;
  double h = 1;
  int nx = 1, ny = 1, nz = 1;
  std::vector<std::int32_t> start, list;

  void build(const double* x, const double* y, const double* z, std::size_t n, double h_min);
  int coord(double v, double l, int nmax) const {
    const double c = (v - l) / h;
    if (!(c > 0)) return 0;  // NaN too
    return c >= double(nmax - 1) ? nmax - 1 : int(c);
  }
  std::int32_t cell_of(Vec3 p) const {
    return std::int32_t((std::size_t(coord(p.z, lo.z, nz)) * ny + coord(p.y, lo.y, ny)) * nx +
                        coord(p.x, lo.x, nx));
  }
  std::size_t cell(int x, int y, int z) const { return (std::size_t(z) * ny + y) * nx + x; }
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

// Interleaved copies of the per-sphere data the pair loop reads at random (a partner's position
// and radius, velocities) and writes (force and torque): a few cache lines per partner instead
// of one per component.
struct HotPos {
  double x, y, z, r;
};
struct HotVel {
  Vec3 v, w;
};
struct HotAcc {
  Vec3 f, t;
};

// Per colour and thread: the next of that thread's slabs of the colour to be claimed.
struct alignas(64) SlabClaim {
  std::atomic<int> next{0};
  SlabClaim() = default;
  SlabClaim(const SlabClaim&) {}
  SlabClaim& operator=(const SlabClaim&) {
    next.store(0);
    return *this;
  }
};

// Arrays filled and drained within one step (or one list build): nothing in them outlives it,
// so a checkpoint never holds them and a copied world starts with its own.
struct StepScratch {
  std::vector<HotPos> hot_pos;
  std::vector<HotVel> hot_vel;
  std::vector<HotAcc> hot_acc;
  std::vector<HotPos> search_pos;  // list positions and radii, for the neighbour search
  std::vector<SlabClaim> slab_claims;
  // Each step's bond results (what each intact bond pushes, and its outcome), computed in lanes
  // (bond_lanes.hpp) before the pairs of the bond's slab, and added in the pair loop.
  std::vector<BondPush> bond_push;
  std::vector<std::uint8_t> bond_outcome;
  bond_lanes::Batch bond_batch;  // the step's bond arrays, as pass 1 set them
  // Resting regions: spheres to wake this step; rows whose sphere and listed partners all rest
  // (nothing to evaluate); the slabs' bonds and the leftovers without those between two resting
  // spheres. Remade when the resting regions are marked dirty (a fresh copy starts dirty).
  std::vector<std::uint8_t> wake, row_quiet;
  std::vector<std::int32_t> rest_slab_bond_start, rest_slab_bonds, rest_leftover;
  bool rest_rows_made = false;
  // Per row, whether its hot copies (position, velocity) were last made while it rested or was
  // held: such a sphere does not move, so while it stays so its copies stay right and the force
  // pass does not make them again. Cleared at every neighbour build (rows may be re-sorted) and
  // checkpoint load.
  std::vector<std::uint8_t> filled_held;
};

}  // namespace furrow::simlink
