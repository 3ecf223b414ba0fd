#pragma once
// The contacts of one sphere with its wall and mesh entries, generic in the contact law (a
// template over it: the force pass instantiates them with ContactLaw, no virtual call). Included
// by forces.cpp only.
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "furrow/dem/boundaries.hpp"
#include "furrow/dem/materials.hpp"

namespace furrow::simlink {

template <class Law>
std::size_t Boundaries::add_wall_contacts(std::size_t i, const SphereAt& s, const MaterialTable& mt, double dt, Vec3& f,
                                          Vec3& t) {
  static_assert(std::is_same_v<typename Law::History, ContactLaw::History>, "a wall entry carries the law's history");
  std::size_t pushing = 0;
  for (std::int32_t e = walls.start[i]; e < walls.start[i + 1]; ++e) {
    const int w = walls.index[e];
    const Wall& wl = walls.walls[w];
    const int pair = s.material * mt.size() + wl.material;
    WallTouch tc;
    if (!mt.has_contact(pair) || !touch_wall(wl, walls.offset[w], s.x, s.r, tc)) {
      walls.history[e] = typename Law::History{};
      walls.out[e] = BoundaryLoad{};
      continue;
    }
    const Vec3 nn = -tc.normal;  // from the particle to the wall
    const Vec3 a = tc.point - s.x;
    const Vec3 vrel = wl.velocity - (s.v + cross(s.w, a));
    const auto& law = mt.contact_at(pair);
    const ContactForce cf =
        Law::force(law, {nn, s.r - tc.distance, vrel, s.w, s.r, 0.0}, Law::damping(law, s.m_eff), dt, walls.history[e]);
    f += cf.force;
    t += cross(a, cf.force);
    walls.out[e] = {-cf.force, cross(tc.point - (wl.point + walls.offset[w]), -cf.force)};
    if (cf.has_moment) {
      t += cf.moment;
      walls.out[e].moment -= cf.moment;
    }
    if (cf.normal_force > 0) ++pushing;
  }
  return pushing;
}

namespace {

// One touch of a sphere with a mesh triangle: the closest point (in the mesh's frame at time 0),
// its distance, which feature of the triangle it lies on, and the triangle.
struct MeshTouch {
  Vec3 q;
  double dist;
  int feature;
  std::int32_t tri;
};

// The distinct touches of a sphere at pl (radius ri) with candidate triangles cand[begin, end):
// faces first, then edges, then vertices, nearest first; an edge or vertex touch whose point
// lies on a triangle already kept is the same contact seen from a neighbouring triangle, and is
// dropped, so shared edges count once. Returns how many were kept (at most max_keep).
int distinct_touches(const Triangle* tris, const std::int32_t* cand, std::int32_t begin, std::int32_t end, Vec3 pl,
                     double ri, MeshTouch* keep, int max_keep) {
  constexpr int kMaxTouch = 16;
  MeshTouch touch[kMaxTouch];
  int nt = 0;
  for (std::int32_t k = begin; k < end && nt < kMaxTouch; ++k) {
    Feature ft;
    const Vec3 q = closest_point_on_triangle(tris[cand[k]], pl, ft);
    const double d2 = norm2(pl - q);
    if (d2 < ri * ri) touch[nt++] = {q, std::sqrt(d2), int(ft), cand[k]};
  }
  std::sort(touch, touch + nt, [](const MeshTouch& a, const MeshTouch& b) {
    return a.feature != b.feature ? a.feature < b.feature : (a.dist != b.dist ? a.dist < b.dist : a.tri < b.tri);
  });
  int nk = 0;
  const double tol = 1e-9 * ri;
  for (int c = 0; c < nt && nk < max_keep; ++c) {
    bool dup = false;
    for (int a = 0; a < nk && !dup; ++a) {
      if (touch[c].feature == int(Feature::face)) break;
      Feature ft;
      const Vec3 q = closest_point_on_triangle(tris[keep[a].tri], touch[c].q, ft);
      dup = norm2(q - touch[c].q) <= tol * tol;
    }
    if (!dup) keep[nk++] = touch[c];
  }
  return nk;
}

}  // namespace

template <class Law>
std::size_t Boundaries::add_mesh_contacts(std::int32_t e, const SphereAt& s, const MaterialTable& mt, double dt, Vec3& f,
                                          Vec3& t) {
  static_assert(std::is_same_v<typename Law::History, decltype(MeshSet::Slot::shear)>,
                "a mesh slot carries the law's history");
  constexpr int kMeshSlots = MeshSet::kSlots;
  const int m = meshes.mesh[e];
  const TriangleMesh& mesh = meshes.meshes[m];
  const Vec3 off = meshes.offset[m];
  const Vec3 pl = s.x - off;  // particle centre in the mesh's frame at time 0
  MeshTouch keep[kMeshSlots];
  const int nk = distinct_touches(meshes.tris.data(), meshes.candidates.data(), meshes.tri_begin[e], meshes.tri_end[e],
                                  pl, s.r, keep, kMeshSlots);
  MeshSet::Slot* slots = &meshes.slots[std::size_t(e) * kMeshSlots];
  MeshSet::Slot fresh[kMeshSlots];
  bool taken[kMeshSlots] = {false, false, false, false};
  BoundaryLoad load{};
  const int pair = s.material * mt.size() + mesh.material;
  const bool has = mt.has_contact(pair);
  std::size_t pushing = 0;
  for (int c = 0; c < nk && has; ++c) {
    const MeshTouch& tc = keep[c];
    const Vec3 nout = tc.dist > 0 ? (1.0 / tc.dist) * (pl - tc.q) : meshes.tri_normal[tc.tri];
    // Carry the history of the previous step's contact with the most similar normal (so it
    // survives the move from one triangle to the next).
    int best = -1;
    double best_dot = 0.7;
    for (int q = 0; q < kMeshSlots; ++q)
      if (slots[q].used && !taken[q] && dot(slots[q].normal, nout) > best_dot) {
        best = q;
        best_dot = dot(slots[q].normal, nout);
      }
    typename Law::History shear{};
    if (best >= 0) {
      taken[best] = true;
      shear = slots[best].shear;
    }
    const Vec3 qw = tc.q + off;
    const Vec3 a = qw - s.x;
    const Vec3 vrel = mesh.velocity - (s.v + cross(s.w, a));
    const auto& law = mt.contact_at(pair);
    const ContactForce cf =
        Law::force(law, {-nout, s.r - tc.dist, vrel, s.w, s.r, 0.0}, Law::damping(law, s.m_eff), dt, shear);
    fresh[c] = {nout, shear, 1};
    f += cf.force;
    t += cross(a, cf.force);
    load.force -= cf.force;
    load.moment += cross(qw - (mesh.reference_point + off), -cf.force);
    if (cf.has_moment) {
      t += cf.moment;
      load.moment -= cf.moment;
    }
    if (cf.normal_force > 0) ++pushing;
  }
  for (int q = 0; q < kMeshSlots; ++q) slots[q] = fresh[q];
  meshes.out[e] = load;
  return pushing;
}

}  // namespace furrow::simlink
