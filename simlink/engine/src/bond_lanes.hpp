#pragma once
// The parallel-bond step over a batch of stored bonds, done before the pair loop: each bond's
// state is updated and what it pushes on its two spheres is written to a per-bond slot, which
// the pair loop then adds in its own fixed order (so where and how the bonds were computed
// never changes a sum). Three kernels give bit-identical results: a scalar reference, and lanes
// of 2 (SSE2, any x86-64) or 4 (AVX, chosen at run time where the CPU has it) bonds at once,
// which do the same IEEE operations in the same order, lane by lane, without fused multiply-add.
#include <cstddef>
#include <cstdint>

#include "furrow/dem/parallel_bond.hpp"

namespace furrow::simlink::bond_lanes {

// Outcome of one bond in a step.
enum : std::uint8_t { kIntact = 0, kBrokeTensile = 1, kBrokeShear = 2, kInactive = 3 };

struct Batch {
  const double* pos = nullptr;  // per sphere: x, y, z, radius (stride 4)
  const double* vel = nullptr;  // per sphere: velocity, angular velocity (stride 6)
  const std::int32_t* i = nullptr;
  const std::int32_t* j = nullptr;
  std::uint8_t* state = nullptr;  // BondState; updated when a bond breaks
  BondForces* forces = nullptr;   // carried forces and moments; updated
  const BondStiffness* constants = nullptr;
  const double* rupture_gap = nullptr;
  double dt = 0;
  // Optional: the bonds to step, by storage index; position k of a range means bond order[k].
  // Null: position k is bond k.
  const std::int32_t* order = nullptr;
  BondPush* push = nullptr;        // out: written for intact bonds
  std::uint8_t* outcome = nullptr;  // out: one of the codes above, for every bond
};

// Steps the bonds at positions [begin, end) of the batch.
using StepFn = void (*)(const Batch&, std::size_t begin, std::size_t end);

void step_scalar(const Batch& a, std::size_t begin, std::size_t end);
void step_sse2(const Batch& a, std::size_t begin, std::size_t end);
// The AVX kernel if this build has one and this CPU runs it, else null.
StepFn step_avx();

// The kernel the engine uses: FURROW_BOND_LANES=scalar|sse2|avx picks one (for benchmarks and
// checks); otherwise AVX where usable, else SSE2.
StepFn chosen_step();
const char* chosen_step_name();

}  // namespace furrow::simlink::bond_lanes
