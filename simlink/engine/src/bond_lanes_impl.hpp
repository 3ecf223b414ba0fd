#pragma once
// The lane kernel of bond_lanes.hpp, written once for W lanes with the compiler's vector
// extension. Included by bond_lanes.cpp (W = 2, baseline SSE2) and bond_lanes_avx.cpp (W = 4,
// built with -mavx). Everything here has internal linkage and calls no shared inline function,
// so no AVX code can be picked by the linker for a caller on a CPU without AVX.
//
// Bit-identity with step_scalar is the point: each line below is the scalar code's expression,
// in the same association order, applied lane-wise. Branches become selects, so both sides of
// the rotation's series/square-root choice are computed and the right one kept per lane.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "bond_lanes.hpp"

#if defined(__FMA__) || defined(__FP_FAST_FMA)
#error "bond lane kernels must be built without FMA (a fused multiply-add rounds differently)"
#endif

namespace furrow::simlink::bond_lanes {
namespace {

template <int W>
struct Lanes;

template <>
struct Lanes<2> {
  typedef double d __attribute__((vector_size(16)));
  typedef long long m __attribute__((vector_size(16)));
  static d sqrt(d x) { return _mm_sqrt_pd(x); }
  static bool all(m x) { return _mm_movemask_pd(__m128d(x)) == 0x3; }
  template <class F>
  static d make(F f) { return d{f(0), f(1)}; }
};

#ifdef __AVX__
template <>
struct Lanes<4> {
  typedef double d __attribute__((vector_size(32)));
  typedef long long m __attribute__((vector_size(32)));
  static d sqrt(d x) { return _mm256_sqrt_pd(x); }
  static bool all(m x) { return _mm256_movemask_pd(__m256d(x)) == 0xf; }
  template <class F>
  static d make(F f) { return d{f(0), f(1), f(2), f(3)}; }
};
#endif

template <int W>
struct Kernel {
  using L = Lanes<W>;
  using d = typename L::d;
  using m = typename L::m;

  static d splat(double x) { return L::make([x](int) { return x; }); }
  static d select(m mask, d a, d b) { return d((m(a) & mask) | (m(b) & ~mask)); }
  static d absolute(d x) { return d(m(x) & ~m(splat(-0.0))); }

  // rotate_into_plane_small of parallel_bond.hpp, lane-wise.
  static void rotate_into_plane(d& vx, d& vy, d& vz, d nx, d ny, d nz) {
    const d a2 = vx * vx + vy * vy + vz * vz;
    const d c = vx * nx + vy * ny + vz * nz;
    const d ux = vx - c * nx, uy = vy - c * ny, uz = vz - c * nz;
    const d q = c * c / a2;
    const m small = q < splat(1e-5);
    const d fs = splat(1.0) + q * (splat(0.5) + splat(0.375) * q);
    d rx = ux * fs, ry = uy * fs, rz = uz * fs;
    if (!L::all(small)) {
      const d b2 = ux * ux + uy * uy + uz * uz;
      const d fl = L::sqrt(a2 / b2);
      const m pos = b2 > splat(0.0);
      rx = select(small, rx, select(pos, ux * fl, ux));
      ry = select(small, ry, select(pos, uy * fl, uy));
      rz = select(small, rz, select(pos, uz * fl, uz));
    }
    const m zero = a2 == splat(0.0);  // the scalar code leaves a zero vector untouched
    vx = select(zero, vx, rx);
    vy = select(zero, vy, ry);
    vz = select(zero, vz, rz);
  }

  // What a group of W bonds comes to in one step: the carried forces and moments updated, what
  // the bonds push on their spheres (f, and the moments on i and j), and the lanes' outcomes.
  struct Group {
    d dist, sn, sx, sy, sz, tw, bx, by, bz;
    d fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz;
    m ruptured, tensile, sheared;
  };

  // The lanes' bonds at positions pos_k...; whether one of them is intact.
  [[gnu::always_inline]] static inline bool lanes_at(const Batch& a, std::size_t pos_k, std::size_t* bi) {
    bool any = false;
    for (int l = 0; l < W; ++l) {
      bi[l] = a.order ? std::size_t(a.order[pos_k + l]) : pos_k + l;
      any |= a.state[bi[l]] == 0;
    }
    return any;
  }

  // The spheres of the bonds two groups ahead, fetched now: they are scattered in memory where
  // the hardware cannot guess them.
  [[gnu::always_inline]] static inline void prefetch_ahead(const Batch& a, std::size_t pos_k, std::size_t end) {
    if (pos_k + 3 * W > end) return;
    for (int l = 0; l < W; ++l) {
      const std::size_t b = a.order ? std::size_t(a.order[pos_k + 2 * W + l]) : pos_k + 2 * W + l;
      const std::size_t pi = std::size_t(a.i[b]), pj = std::size_t(a.j[b]);
      __builtin_prefetch(a.pos + pi * 4);
      __builtin_prefetch(a.pos + pj * 4);
      __builtin_prefetch(a.vel + pi * 6);
      __builtin_prefetch(a.vel + pj * 6);
    }
  }

  // update_parallel_bond of the lanes' bonds, lane-wise: the bond's normal and contact arms, the
  // relative motion over dt, the carried forces turned into the new plane and incremented, the
  // rim stresses against the strengths, and what the bond pushes.
  [[gnu::always_inline]] static inline Group step_lanes(const Batch& a, const std::size_t* bi) {
    std::size_t I[W], J[W];
    for (int l = 0; l < W; ++l) {
      I[l] = std::size_t(a.i[bi[l]]);
      J[l] = std::size_t(a.j[bi[l]]);
    }
    const double* pos = a.pos;
    const double* vel = a.vel;
    auto p_at = [&](const std::size_t* idx, int field) {
      return L::make([&](int l) { return pos[idx[l] * 4 + field]; });
    };
    auto v_at = [&](const std::size_t* idx, int field) {
      return L::make([&](int l) { return vel[idx[l] * 6 + field]; });
    };
    auto s_at = [&](int l) -> const BondForces& { return a.forces[bi[l]]; };
    auto k_at = [&](int l) -> const BondStiffness& { return a.constants[bi[l]]; };

    const d xi = p_at(I, 0), yi = p_at(I, 1), zi = p_at(I, 2), ri = p_at(I, 3);
    const d xj = p_at(J, 0), yj = p_at(J, 1), zj = p_at(J, 2), rj = p_at(J, 3);
    const d dx = xj - xi, dy = yj - yi, dz = zj - zi;
    const d dist = L::sqrt(dx * dx + dy * dy + dz * dz);
    const d inv = splat(1.0) / dist;
    const d nx = inv * dx, ny = inv * dy, nz = inv * dz;
    const d gap = dist - ri - rj;
    const d rupture = L::make([&](int l) { return a.rupture_gap[bi[l]]; });
    const m ruptured = gap > rupture;
    const d half = splat(0.5);
    const d ga = ri + half * gap, gb = -(rj + half * gap);
    const d aix = ga * nx, aiy = ga * ny, aiz = ga * nz;
    const d ajx = gb * nx, ajy = gb * ny, ajz = gb * nz;
    const d vix = v_at(I, 0), viy = v_at(I, 1), viz = v_at(I, 2);
    const d wix = v_at(I, 3), wiy = v_at(I, 4), wiz = v_at(I, 5);
    const d vjx = v_at(J, 0), vjy = v_at(J, 1), vjz = v_at(J, 2);
    const d wjx = v_at(J, 3), wjy = v_at(J, 4), wjz = v_at(J, 5);
    // vrel = (vj + wj x aj) - (vi + wi x ai)
    const d vrx = (vjx + (wjy * ajz - wjz * ajy)) - (vix + (wiy * aiz - wiz * aiy));
    const d vry = (vjy + (wjz * ajx - wjx * ajz)) - (viy + (wiz * aix - wix * aiz));
    const d vrz = (vjz + (wjx * ajy - wjy * ajx)) - (viz + (wix * aiy - wiy * aix));
    const d dt = splat(a.dt);
    const d dux = dt * vrx, duy = dt * vry, duz = dt * vrz;
    const d dthx = dt * (wjx - wix), dthy = dt * (wjy - wiy), dthz = dt * (wjz - wiz);

    d sn = L::make([&](int l) { return s_at(l).normal_force; });
    d sx = L::make([&](int l) { return s_at(l).shear_force.x; });
    d sy = L::make([&](int l) { return s_at(l).shear_force.y; });
    d sz = L::make([&](int l) { return s_at(l).shear_force.z; });
    d tw = L::make([&](int l) { return s_at(l).twist_moment; });
    d bx = L::make([&](int l) { return s_at(l).bending_moment.x; });
    d by = L::make([&](int l) { return s_at(l).bending_moment.y; });
    d bz = L::make([&](int l) { return s_at(l).bending_moment.z; });
    rotate_into_plane(sx, sy, sz, nx, ny, nz);
    rotate_into_plane(bx, by, bz, nx, ny, nz);
    const d dun = dux * nx + duy * ny + duz * nz;
    const d dusx = dux - dun * nx, dusy = duy - dun * ny, dusz = duz - dun * nz;
    const d dtn = dthx * nx + dthy * ny + dthz * nz;
    const d dtsx = dthx - dtn * nx, dtsy = dthy - dtn * ny, dtsz = dthz - dtn * nz;
    const d kn = L::make([&](int l) { return k_at(l).normal_n_per_m; });
    const d ks = L::make([&](int l) { return k_at(l).shear_n_per_m; });
    const d kt = L::make([&](int l) { return k_at(l).twist_nm_per_rad; });
    const d kb = L::make([&](int l) { return k_at(l).bend_nm_per_rad; });
    sn = sn + kn * dun;
    sx = sx + ks * dusx;
    sy = sy + ks * dusy;
    sz = sz + ks * dusz;
    tw = tw + kt * dtn;
    bx = bx + kb * dtsx;
    by = by + kb * dtsy;
    bz = bz + kb * dtsz;
    const d inv_area = L::make([&](int l) { return k_at(l).inv_area; });
    const d rim_i = L::make([&](int l) { return k_at(l).rim_over_inertia; });
    const d rim_j = L::make([&](int l) { return k_at(l).rim_over_polar; });
    const d sigma = sn * inv_area + L::sqrt(bx * bx + by * by + bz * bz) * rim_i;
    const d tau = L::sqrt(sx * sx + sy * sy + sz * sz) * inv_area + absolute(tw) * rim_j;
    const m tensile = sigma >= L::make([&](int l) { return k_at(l).normal_strength_pa; });
    const m sheared = tau >= L::make([&](int l) { return k_at(l).shear_strength_pa; });
    // What the bond pushes: f = N n + S, moment M = T n + B; on i: ai x f + M, on j: aj x (-f) - M.
    const d fx = sn * nx + sx, fy = sn * ny + sy, fz = sn * nz + sz;
    const d mx = tw * nx + bx, my = tw * ny + by, mz = tw * nz + bz;
    const d tix = (aiy * fz - aiz * fy) + mx, tiy = (aiz * fx - aix * fz) + my, tiz = (aix * fy - aiy * fx) + mz;
    const d gx = -fx, gy = -fy, gz = -fz;
    const d tjx = (ajy * gz - ajz * gy) - mx, tjy = (ajz * gx - ajx * gz) - my, tjz = (ajx * gy - ajy * gx) - mz;
    return {dist, sn, sx, sy, sz, tw, bx, by, bz, fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, ruptured, tensile, sheared};
  }

  // Each lane's outcome, and for an intact bond its new forces and what it pushes; a broken one is
  // marked and its forces cleared.
  [[gnu::always_inline]] static inline void store_lanes(const Batch& a, const std::size_t* bi, const Group& g) {
    for (int l = 0; l < W; ++l) {
      const std::size_t q = bi[l];
      if (a.state[q] != 0 || g.dist[l] == 0) {
        a.outcome[q] = kInactive;
        continue;
      }
      std::uint8_t out = kIntact;
      if (g.ruptured[l]) out = kBrokeTensile;
      else if (g.tensile[l]) out = kBrokeTensile;
      else if (g.sheared[l]) out = kBrokeShear;
      a.outcome[q] = out;
      BondForces& st = a.forces[q];
      if (out != kIntact) {
        a.state[q] = out;  // the BondState codes equal the outcome codes
        st.normal_force = 0;
        st.shear_force.x = st.shear_force.y = st.shear_force.z = 0;
        st.twist_moment = 0;
        st.bending_moment.x = st.bending_moment.y = st.bending_moment.z = 0;
        continue;
      }
      st.normal_force = g.sn[l];
      st.shear_force.x = g.sx[l];
      st.shear_force.y = g.sy[l];
      st.shear_force.z = g.sz[l];
      st.twist_moment = g.tw[l];
      st.bending_moment.x = g.bx[l];
      st.bending_moment.y = g.by[l];
      st.bending_moment.z = g.bz[l];
      BondPush& p = a.push[q];
      p.f.x = g.fx[l];
      p.f.y = g.fy[l];
      p.f.z = g.fz[l];
      p.ti.x = g.tix[l];
      p.ti.y = g.tiy[l];
      p.ti.z = g.tiz[l];
      p.tj.x = g.tjx[l];
      p.tj.y = g.tjy[l];
      p.tj.z = g.tjz[l];
    }
  }

  static void run(const Batch& a, std::size_t begin, std::size_t end) {
    std::size_t pos_k = begin;
    for (; pos_k + W <= end; pos_k += W) {
      std::size_t bi[W];  // the lanes' bonds
      if (!lanes_at(a, pos_k, bi)) {
        for (int l = 0; l < W; ++l) a.outcome[bi[l]] = kInactive;
        continue;
      }
      prefetch_ahead(a, pos_k, end);
      store_lanes(a, bi, step_lanes(a, bi));
    }
    if (pos_k < end) step_scalar(a, pos_k, end);  // the last few (fewer than W)
  }
};

}  // namespace
}  // namespace furrow::simlink::bond_lanes
