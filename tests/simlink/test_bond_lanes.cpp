// The bond lane kernels (2 lanes SSE2, 4 lanes AVX) against the scalar reference: the same
// bonds in, bit-for-bit the same states, carried forces, pushes and outcomes out. The batch is
// random but built to reach every branch (intact, tensile and shear breaks, liquid-bridge
// rupture, bonds already broken, carried vectors that turn a lot in one step and so take the
// square-root path of the rotation, zero carried vectors), and the test checks that it did.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "bond_lanes.hpp"

using namespace furrow::simlink;
namespace bl = furrow::simlink::bond_lanes;

namespace {

struct BatchData {
  std::vector<double> pos, vel, rupture;
  std::vector<std::int32_t> i, j;
  std::vector<std::uint8_t> state, outcome;
  std::vector<BondForces> forces;
  std::vector<BondStiffness> constants;
  std::vector<BondPush> push;
  double dt = 1e-5;

  bl::Batch batch() {
    bl::Batch b;
    b.pos = pos.data();
    b.vel = vel.data();
    b.i = i.data();
    b.j = j.data();
    b.state = state.data();
    b.forces = forces.data();
    b.constants = constants.data();
    b.rupture_gap = rupture.data();
    b.dt = dt;
    b.push = push.data();
    b.outcome = outcome.data();
    return b;
  }
};

// Spheres on a jittered grid, bonds between grid neighbours (so gaps are small, as in a bed).
BatchData random_batch(std::size_t n_bonds, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BatchData d;
  const int side = 12;
  const double r = 0.01;
  const std::size_t n = std::size_t(side) * side * side;
  for (std::size_t p = 0; p < n; ++p) {
    const double gx = double(p % side), gy = double((p / side) % side), gz = double(p / (side * side));
    d.pos.insert(d.pos.end(), {gx * 2 * r + 2e-4 * u(rng), gy * 2 * r + 2e-4 * u(rng), gz * 2 * r + 2e-4 * u(rng),
                               r * (1.0 + 0.05 * u(rng))});
    d.vel.insert(d.vel.end(), {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng), 20 * u(rng), 20 * u(rng), 20 * u(rng)});
  }
  for (std::size_t b = 0; b < n_bonds; ++b) {
    const std::int32_t a = std::int32_t(rng() % (n - 1));
    std::int32_t c = a + 1;  // x neighbour, or y / z neighbour below
    const int dir = int(rng() % 3);
    if (dir == 1 && a + side < std::int32_t(n)) c = a + side;
    if (dir == 2 && a + side * side < std::int32_t(n)) c = a + side * side;
    d.i.push_back(a);
    d.j.push_back(c);
    // Rim stresses here are up to about 2 MPa: a third of the bonds are strong, a third weak in
    // tension, a third weak in shear.
    const int weak = int(rng() % 3);
    const double sigma_c = weak == 1 ? 1e6 * (1.0 + u(rng)) : 1e8, tau_c = weak == 2 ? 1e6 * (1.0 + u(rng)) : 1e8;
    const ParallelBondModel m{1.0, 1e9, 8e8, sigma_c, tau_c, 0};
    d.constants.push_back(bond_stiffness(m, bond_geometry(m, d.pos[a * 4 + 3], d.pos[c * 4 + 3])));
    BondForces f;
    const int kind = int(rng() % 6);
    if (kind > 0) {  // kind 0 keeps zero carried vectors
      f.normal_force = 200 * u(rng);
      f.shear_force = {300 * u(rng), 300 * u(rng), 300 * u(rng)};
      f.twist_moment = 0.2 * u(rng);
      f.bending_moment = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
    }
    d.forces.push_back(f);
    d.state.push_back(rng() % 10 == 0 ? std::uint8_t(1 + rng() % 2) : 0);
    d.rupture.push_back(rng() % 8 == 0 ? 1e-4 * (u(rng) + 1.0) : INFINITY);
  }
  d.outcome.assign(n_bonds, 0xff);
  d.push.assign(n_bonds, BondPush{});
  return d;
}

void expect_same(const BatchData& a, const BatchData& b, const char* what) {
  ASSERT_EQ(a.state.size(), b.state.size());
  EXPECT_EQ(0, std::memcmp(a.state.data(), b.state.data(), a.state.size())) << what << ": states differ";
  EXPECT_EQ(0, std::memcmp(a.outcome.data(), b.outcome.data(), a.outcome.size())) << what << ": outcomes differ";
  std::size_t force_mismatch = 0, push_mismatch = 0;
  for (std::size_t q = 0; q < a.state.size(); ++q) {
    if (std::memcmp(&a.forces[q], &b.forces[q], sizeof(BondForces)) != 0) ++force_mismatch;
    if (std::memcmp(&a.push[q], &b.push[q], sizeof(BondPush)) != 0) ++push_mismatch;
  }
  EXPECT_EQ(force_mismatch, 0u) << what << ": bonds whose carried forces differ in some bit";
  EXPECT_EQ(push_mismatch, 0u) << what << ": bonds whose push differs in some bit";
}

std::vector<std::pair<bl::StepFn, const char*>> lane_kernels() {
  std::vector<std::pair<bl::StepFn, const char*>> k{{bl::step_sse2, "sse2"}};
  if (bl::StepFn avx = bl::step_avx()) k.emplace_back(avx, "avx");
  return k;
}

}  // namespace

TEST(BondLanes, EveryKernelGivesTheScalarResultBitForBit) {
  constexpr std::size_t nb = 4003;  // not a multiple of 4: the tail goes through as well
  const BatchData input = random_batch(nb, 7);
  BatchData ref = input;
  bl::step_scalar(ref.batch(), 0, nb);

  // The batch reaches every branch (otherwise a kernel could be wrong where nothing looks).
  std::size_t counts[4] = {0, 0, 0, 0}, ruptured = 0, turned = 0, zero = 0;
  for (std::size_t q = 0; q < nb; ++q) {
    ++counts[ref.outcome[q]];
    if (input.state[q] == 0 && ref.state[q] == 1 && !std::isinf(input.rupture[q])) ++ruptured;
    const BondForces& f = input.forces[q];
    const double* pi = &input.pos[std::size_t(input.i[q]) * 4];
    const double* pj = &input.pos[std::size_t(input.j[q]) * 4];
    const Vec3 n = Vec3{pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]} * (1.0 / norm(Vec3{pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]}));
    if (norm2(f.shear_force) == 0) ++zero;
    else if (std::pow(dot(f.shear_force, n), 2) / norm2(f.shear_force) >= 1e-5) ++turned;
  }
  EXPECT_GT(counts[bl::kIntact], nb / 4);
  EXPECT_GT(counts[bl::kBrokeTensile], 20u);
  EXPECT_GT(counts[bl::kBrokeShear], 20u);
  EXPECT_GT(counts[bl::kInactive], 20u);
  EXPECT_GT(ruptured, 5u);
  EXPECT_GT(turned, 100u);
  EXPECT_GT(zero, 100u);

  for (auto [fn, name] : lane_kernels()) {
    BatchData got = input;
    fn(got.batch(), 0, nb);
    expect_same(ref, got, name);
    // A range that starts off the lane boundary and ends short of the batch.
    BatchData part = input, part_ref = input;
    fn(part.batch(), 3, nb - 5);
    bl::step_scalar(part_ref.batch(), 3, nb - 5);
    expect_same(part_ref, part, name);
    // Bonds picked through an order list (as a slab steps its own bonds): every other bond,
    // shuffled.
    std::vector<std::int32_t> order;
    for (std::size_t q = 0; q < nb; q += 2) order.push_back(std::int32_t(q));
    std::shuffle(order.begin(), order.end(), std::mt19937_64(11));
    BatchData picked = input, picked_ref = input;
    bl::Batch pb = picked.batch(), pr = picked_ref.batch();
    pb.order = pr.order = order.data();
    fn(pb, 0, order.size());
    bl::step_scalar(pr, 0, order.size());
    expect_same(picked_ref, picked, name);
    EXPECT_EQ(picked.outcome[1], 0xff) << "a bond not in the order list was stepped";
  }
}

TEST(BondLanes, TheKernelTheEngineUsesIsALaneKernelOnThisCpu) {
  // Where AVX exists the engine takes it (unless FURROW_BOND_LANES says otherwise).
  const char* forced = std::getenv("FURROW_BOND_LANES");
  if (forced) GTEST_SKIP() << "FURROW_BOND_LANES=" << forced;
  EXPECT_STREQ(bl::chosen_step_name(), bl::step_avx() ? "avx" : "sse2");
}
