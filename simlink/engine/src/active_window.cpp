// The active window: the tool's distance field, the evaluation that holds and activates
// spheres as the tool travels, and its part of the checkpoint (active_window.hpp).
#include "furrow/dem/active_window.hpp"

#include <algorithm>
#include <cmath>

#include "furrow/common/error.hpp"
#include "furrow/dem/boundaries.hpp"
#include "furrow/dem/resting.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::simlink {

namespace {

// The field's cells: a quarter of the reach, so that the conservative margin (half a diagonal,
// 0.43 of a cell) adds at most 11 % to the reach.
constexpr double kCellsPerReach = 4;
// A grid larger than this many cells is refused (a reach far too small for the tool).
constexpr std::size_t kMaxCells = 20'000'000;

}  // namespace

void ActiveWindow::set_rule(const ActiveWindowRule& rule, const Boundaries& bounds) {
  if (rule.enabled) {
    if (rule.mesh < 0 || std::size_t(rule.mesh) >= bounds.num_meshes())
      throw Error("active window: mesh " + std::to_string(rule.mesh) + " does not exist (" +
                  std::to_string(bounds.num_meshes()) + " meshes)");
    if (!(rule.update_m > 0)) throw Error("active window: update_m must be > 0");
    if (!(rule.reach_m >= 4 * rule.update_m))
      throw Error("active window: reach_m must be at least 4 x update_m (the tool moves update_m between evaluations)");
    if (!(rule.ahead_m >= 0)) throw Error("active window: ahead_m must be >= 0");
    if (!(rule.settle_speed_mps >= 0)) throw Error("active window: settle_speed_mps must be >= 0");
    if (bounds.mesh(rule.mesh).triangles.empty()) throw Error("active window: the mesh has no triangles");
  }
  const bool field_stale =
      !rule_.enabled || rule.mesh != rule_.mesh || rule.reach_m != rule_.reach_m || rule.ahead_m != rule_.ahead_m;
  rule_ = rule;
  if (rule.enabled && field_stale) make_field(bounds.mesh(rule.mesh).triangles);
  last_update_ = -1;  // evaluated again at the next step
}

void ActiveWindow::make_field(const std::vector<Triangle>& tris) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Triangle& t : tris)
    for (const Vec3& v : {t.a, t.b, t.c}) {
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
    }
  cell_ = rule_.reach_m / kCellsPerReach;
  const double grow = rule_.reach_m + cell_;
  lo_ = lo - Vec3{grow, grow, grow};
  const Vec3 size = hi - lo + Vec3{2 * grow + rule_.ahead_m, 2 * grow, 2 * grow};
  nx_ = std::max(1, int(std::ceil(size.x / cell_)));
  ny_ = std::max(1, int(std::ceil(size.y / cell_)));
  nz_ = std::max(1, int(std::ceil(size.z / cell_)));
  const std::size_t cells = std::size_t(nx_) * std::size_t(ny_) * std::size_t(nz_);
  if (cells > kMaxCells) throw Error("active window: the tool's distance field would need " + std::to_string(cells) + " cells");
  near_.assign(cells, 0);
  const double limit = rule_.reach_m + 0.5 * std::sqrt(3.0) * cell_;
  const double limit2 = limit * limit;
  for (int k = 0; k < nz_; ++k)
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) {
        const Vec3 c = lo_ + Vec3{(i + 0.5) * cell_, (j + 0.5) * cell_, (k + 0.5) * cell_};
        bool is_near = false;
        for (std::size_t t = 0; t < tris.size() && !is_near; ++t) {
          Feature f;
          is_near = norm2(closest_point_on_triangle(tris[t], c, f) - c) <= limit2;
        }
        near_[(std::size_t(k) * ny_ + j) * nx_ + i] = is_near ? 1 : 0;
      }
  // Ahead (+x, the travel) of a near cell, ahead_m more is near: a bonded soil carries the
  // tool's push far forward, and a held boundary close ahead of the tool stiffens it
  // (docs/subsoiler.md, "The active window").
  const int ahead_cells = int(std::ceil(rule_.ahead_m / cell_));
  for (int k = 0; k < nz_; ++k)
    for (int j = 0; j < ny_; ++j) {
      int last_near = -1 - ahead_cells;
      for (int i = 0; i < nx_; ++i) {
        std::uint8_t& c = near_[(std::size_t(k) * ny_ + j) * nx_ + i];
        if (c == 1) last_near = i;
        else if (i - last_near <= ahead_cells) c = 2;  // marked apart, so it does not extend itself
      }
    }
  // Everything above a near cell is near too: the soil over the tool, up to the surface, is what
  // a tine heaves; a held lid over it would hold the soil down.
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i)
      for (int k = 1; k < nz_; ++k)
        if (near_[(std::size_t(k - 1) * ny_ + j) * nx_ + i]) near_[(std::size_t(k) * ny_ + j) * nx_ + i] = 1;
}

bool ActiveWindow::near(Vec3 q) const {
  const double ci = std::floor((q.x - lo_.x) / cell_), cj = std::floor((q.y - lo_.y) / cell_),
               ck = std::floor((q.z - lo_.z) / cell_);
  // Outside the grid (NaN too) is farther than the reach.
  if (!(ci >= 0 && cj >= 0 && ck >= 0 && ci < nx_ && cj < ny_)) return false;
  if (ck >= nz_) return near_[(std::size_t(nz_ - 1) * ny_ + std::size_t(cj)) * nx_ + std::size_t(ci)] != 0;  // above
  return near_[(std::size_t(ck) * ny_ + std::size_t(cj)) * nx_ + std::size_t(ci)] != 0;
}

void ActiveWindow::follow(Particles& p, const Boundaries& bounds, Resting& resting) {
  if (!rule_.enabled) return;
  const Vec3 offset = bounds.mesh_offset(rule_.mesh);
  const auto travelled = std::int64_t(std::floor(norm(offset) / rule_.update_m));
  if (travelled == last_update_) return;
  last_update_ = travelled;
  ++evaluations_;
  const double slow2 = rule_.settle_speed_mps * rule_.settle_speed_mps;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    const bool in_reach = near(Vec3{p.x[i], p.y[i], p.z[i]} - offset);
    if (resting.at(i)) {
      if (in_reach) resting.release(i), ++activations_;
    } else if (!in_reach && p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i] <= slow2) {
      resting.hold(i, p);
      ++holds_;
    }
  }
}

void ActiveWindow::save(const h5::Group& root) const {
  if (!rule_.enabled && evaluations_ == 0) return;  // a world without a window writes what it did before
  const auto g = root.create_group("active_window");
  g.set_attr("last_update", last_update_);
  g.set_attr("activations", std::int64_t(activations_));
  g.set_attr("holds", std::int64_t(holds_));
  g.set_attr("evaluations", evaluations_);
}

void ActiveWindow::load(const h5::Group& root) {
  if (!root.exists("active_window")) {
    last_update_ = -1;
    activations_ = holds_ = 0;
    evaluations_ = 0;
    return;
  }
  const auto g = root.open_group("active_window");
  last_update_ = g.attr_int("last_update");
  activations_ = std::size_t(g.attr_int("activations"));
  holds_ = std::size_t(g.attr_int("holds"));
  evaluations_ = g.attr_int("evaluations");
}

}  // namespace furrow::simlink
