#include "bond_lanes.hpp"

#include <cstdlib>
#include <cstring>

#include "bond_lanes_impl.hpp"

namespace furrow::simlink::bond_lanes {

#ifdef FURROW_BOND_LANES_AVX
extern const StepFn step_avx_kernel;  // bond_lanes_avx.cpp
#endif

void step_scalar(const Batch& a, std::size_t begin, std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) {
    const std::size_t b = a.order ? std::size_t(a.order[k]) : k;
    a.outcome[b] = kInactive;
    if (a.state[b] != 0) continue;
    const double* pi = a.pos + std::size_t(a.i[b]) * 4;
    const double* pj = a.pos + std::size_t(a.j[b]) * 4;
    const Vec3 d{pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]};
    const double dist = norm(d);
    if (dist == 0) continue;
    const Vec3 nn = (1.0 / dist) * d;
    const double gap = dist - pi[3] - pj[3];
    BondForces& s = a.forces[b];
    if (gap > a.rupture_gap[b]) {  // the liquid bridge has drawn out until it snapped
      a.state[b] = std::uint8_t(BondState::broken_tensile);
      s = BondForces{};
      a.outcome[b] = kBrokeTensile;
      continue;
    }
    const Vec3 ai = (pi[3] + 0.5 * gap) * nn, aj = -(pj[3] + 0.5 * gap) * nn;
    const double* vi = a.vel + std::size_t(a.i[b]) * 6;
    const double* vj = a.vel + std::size_t(a.j[b]) * 6;
    const Vec3 wi{vi[3], vi[4], vi[5]}, wj{vj[3], vj[4], vj[5]};
    const Vec3 vrel = (Vec3{vj[0], vj[1], vj[2]} + cross(wj, aj)) - (Vec3{vi[0], vi[1], vi[2]} + cross(wi, ai));
    const BondState st = update_parallel_bond(a.constants[b], nn, a.dt * vrel, a.dt * (wj - wi), s);
    if (st != BondState::intact) {
      a.state[b] = std::uint8_t(st);
      s = BondForces{};
      a.outcome[b] = std::uint8_t(st);
      continue;
    }
    BondPush& p = a.push[b];
    p.f = s.normal_force * nn + s.shear_force;
    const Vec3 mom = s.twist_moment * nn + s.bending_moment;
    p.ti = cross(ai, p.f) + mom;
    p.tj = cross(aj, -p.f) - mom;
    a.outcome[b] = kIntact;
  }
}

void step_sse2(const Batch& a, std::size_t begin, std::size_t end) { Kernel<2>::run(a, begin, end); }

StepFn step_avx() {
#ifdef FURROW_BOND_LANES_AVX
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx")) return step_avx_kernel;
#endif
  return nullptr;
}

namespace {
struct Choice {
  StepFn fn;
  const char* name;
};
Choice choose() {
  const char* want = std::getenv("FURROW_BOND_LANES");
  if (want && std::strcmp(want, "scalar") == 0) return {step_scalar, "scalar"};
  if (want && std::strcmp(want, "sse2") == 0) return {step_sse2, "sse2"};
  if (StepFn avx = step_avx()) return {avx, "avx"};
  return {step_sse2, "sse2"};
}
const Choice& choice() {
  static const Choice c = choose();
  return c;
}
}  // namespace

StepFn chosen_step() { return choice().fn; }
const char* chosen_step_name() { return choice().name; }

}  // namespace furrow::simlink::bond_lanes
