// The neighbour build: the cell grid, the sphere pairs within the skin (a half list, with the
// contact law's history carried over from the old list), the wall and mesh entries, the slabs
// the force passes are scheduled by, and the bond rows that follow the slabs.
#include <numeric>

#include "world_internal.hpp"

namespace furrow::simlink {

void CellGrid::build(const double* x, const double* y, const double* z, std::size_t n, double h_min) {
  Vec3 hi{-1e300, -1e300, -1e300};
  lo = {1e300, 1e300, 1e300};
  for (std::size_t i = 0; i < n; ++i) {
    lo.x = std::min(lo.x, x[i]); lo.y = std::min(lo.y, y[i]); lo.z = std::min(lo.z, z[i]);
    hi.x = std::max(hi.x, x[i]); hi.y = std::max(hi.y, y[i]); hi.z = std::max(hi.z, z[i]);
  }
  if (n == 0) lo = hi = {};
  h = h_min > 0 ? h_min : 1.0;
  // Keep the cell count proportional to N even if one particle flew far away; counted in
  // doubles, since a span of 1e100 m over a 1 cm cell is no int. A span that is not finite
  // (a particle gone to infinity) gets one cell: the search is then slow, never wrong.
  const Vec3 span = hi - lo;
  if (!(std::isfinite(span.x) && std::isfinite(span.y) && std::isfinite(span.z))) {
    nx = ny = nz = 1;
    h = std::numeric_limits<double>::infinity();
  } else {
    for (;;) {
      const double cx = std::floor(span.x / h) + 1, cy = std::floor(span.y / h) + 1, cz = std::floor(span.z / h) + 1;
      if (cx * cy * cz <= 8.0 * double(n) + 64.0) {
        nx = int(cx), ny = int(cy), nz = int(cz);
        break;
      }
      h *= 1.5;
    }
  }
  const std::size_t nc = std::size_t(nx) * ny * nz;
  start.assign(nc + 1, 0);
  list.resize(n);
  std::vector<std::int32_t> cell_index(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_index[i] = cell_of({x[i], y[i], z[i]});
    ++start[cell_index[i] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) list[fill[cell_index[i]]++] = std::int32_t(i);
}

namespace {

// Appends to `out` the partners j > self of sphere `self` whose surfaces are within `skin`, in
// cell order; returns how many.
std::int32_t search_partners(const CellGrid& g, const HotPos* S, std::int32_t self, double skin,
                             std::vector<std::int32_t>& out) {
  const double xi = S[self].x, yi = S[self].y, zi = S[self].z, ri = S[self].r;
  const int cx = g.coord(xi, g.lo.x, g.nx), cy = g.coord(yi, g.lo.y, g.ny), cz = g.coord(zi, g.lo.z, g.nz);
  const std::int32_t* L = g.list.data();
  std::int32_t found = 0;
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nz) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.ny) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= g.nx) continue;
        const std::size_t c = g.cell(x, y, z);
        // A cell lists its particles in ascending index and the list is half (j > i): skip to
        // the first j > i. Just after a sort the cells ordered before i's hold only lower
        // indices, so they cost one load each instead of a pass over their spheres.
        std::int32_t k = g.start[c];
        const std::int32_t k_end = g.start[c + 1];
        if (k == k_end || L[k_end - 1] <= self) continue;
        if (L[k] <= self) k = std::int32_t(std::upper_bound(L + k, L + k_end, self) - L);
        for (; k < k_end; ++k) {
          const std::int32_t j = L[k];
          const HotPos q = S[j];
          const double ddx = q.x - xi, ddy = q.y - yi, ddz = q.z - zi;
          const double cut = ri + q.r + skin;
          if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) {
            out.push_back(j);
            ++found;
          }
        }
      }
    }
  }
  return found;
}

}  // namespace

void World::rebuild() {
  const std::size_t n = p_.size();
  ++rebuilds_;
  rest_dirty_ = true;  // new rows: which of them have nothing to evaluate is made anew
  xr_ = p_.x; yr_ = p_.y; zr_ = p_.z;
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  std::vector<std::int64_t> perm_old(n);
  std::iota(perm_old.begin(), perm_old.end(), 0);
  if (sort_interval_ > 0 && (rebuilds_ - 1) % std::size_t(sort_interval_) == 0 && n > 0) {
    // Sort particles by cell so that neighbours sit close in memory, with the slabs' axis (the
    // packing's longest, see build_slabs) as the slowest-varying key: each slab, and so each
    // thread's run of slabs, is then one stretch of memory.
    const double* c[3] = {xr_.data(), yr_.data(), zr_.data()};
    const int axis = longest_axis().axis;
    if (axis != 2) std::swap(c[axis], c[2]);
    CellGrid g;
    g.build(c[0], c[1], c[2], n, 2 * rmax + skin_);
    apply_permutation(g.list);
    for (std::size_t k = 0; k < n; ++k) perm_old[k] = g.list[k];
  }
  build_neighbours(perm_old);
  wall_offset_ref_ = wall_offset_;
  mesh_offset_ref_ = mesh_offset_;
}

void World::build_neighbours(const std::vector<std::int64_t>& perm_old) {
  const std::size_t n = p_.size();
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  CellGrid g;
  g.build(xr_.data(), yr_.data(), zr_.data(), n, 2 * rmax + skin_);

  // Keep the old list to carry the histories over (matched by partner).
  std::vector<std::int32_t> old_start, old_j;
  std::vector<ContactLaw::History> old_history;
  old_start.swap(nbr_start_);
  old_j.swap(nbr_j_);
  old_history.swap(pair_shear_);
  build_pair_list(g);
  pair_shear_.assign(nbr_j_.size(), ContactLaw::History{});
  refresh_pair_damping();
  build_slabs();
  if (old_start.size() == n + 1) carry_pair_history(old_start, old_j, old_history, perm_old);
  build_wall_entries(perm_old);
  build_mesh_entries(g, rmax, perm_old);
}

void World::build_pair_list(const CellGrid& g) {
  const std::size_t n = p_.size();
  // What the search reads of each candidate, interleaved: one cache line a candidate, not four.
  std::vector<HotPos>& search = scratch_->search_pos;
  search.resize(n);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) search[i] = {xr_[i], yr_[i], zr_[i], p_.radius[i]};
  const HotPos* S = search.data();
  std::vector<std::int32_t> count(n, 0);
  const int max_threads = omp_get_max_threads();
  std::vector<std::vector<std::int32_t>> local(max_threads);
  std::vector<std::size_t> chunk_begin(max_threads + 1, n);
  int used_threads = 1;
  const double skin = skin_;
  // One contiguous chunk of particles per thread.
#pragma omp parallel if (n >= kParallelMin)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    used_threads = nt;
    const std::size_t b = n * t / nt, e = n * (t + 1) / nt;
    chunk_begin[t] = b;
    // Filled in a vector of this thread's own: the threads' vectors side by side in `local`
    // share a cache line, and every push_back would move it between the cores.
    std::vector<std::int32_t> out;
    out.reserve(std::size_t(8) * (e - b));
    for (std::size_t i = b; i < e; ++i) count[i] = search_partners(g, S, std::int32_t(i), skin, out);
    local[t] = std::move(out);
  }
  nbr_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) nbr_start_[i + 1] = nbr_start_[i] + count[i];
  nbr_j_.resize(nbr_start_[n]);
  for (int t = 0; t < used_threads; ++t)
    std::copy(local[t].begin(), local[t].end(), nbr_j_.begin() + nbr_start_[chunk_begin[t]]);
}

void World::carry_pair_history(const std::vector<std::int32_t>& old_start, const std::vector<std::int32_t>& old_j,
                               const std::vector<ContactLaw::History>& old_history,
                               const std::vector<std::int64_t>& perm_old) {
  const std::size_t n = p_.size();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
      const std::size_t j = nbr_j_[k];
      std::int64_t a = perm_old[i], b = perm_old[j];
      if (a > b) std::swap(a, b);
      for (std::int32_t q = old_start[a]; q < old_start[a + 1]; ++q)
        if (old_j[q] == b) {
          pair_shear_[k] = old_history[q];
          break;
        }
    }
  }
}

void World::build_wall_entries(const std::vector<std::int64_t>& perm_old) {
  // Entries for the particles within radius + boundary skin of a wall.
  const std::size_t n = p_.size();
  const double skin = boundary_skin_;
  std::vector<std::int32_t> o_start, o_idx;
  std::vector<ContactLaw::History> o_shear;
  o_start.swap(wall_start_);
  o_idx.swap(wall_idx_);
  o_shear.swap(wall_shear_);
  const bool have = o_start.size() == n + 1;
  std::vector<std::int32_t> wc(n, 0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{xr_[i], yr_[i], zr_[i]};
    WallTouch t;
    for (std::size_t w = 0; w < walls_.size(); ++w)
      if (touch_wall(walls_[w], wall_offset_[w], p, p_.radius[i] + skin, t)) ++wc[i];
  }
  wall_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) wall_start_[i + 1] = wall_start_[i] + wc[i];
  wall_idx_.resize(wall_start_[n]);
  wall_shear_.assign(wall_idx_.size(), ContactLaw::History{});
  wall_out_.assign(wall_idx_.size(), BoundaryLoad{});
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{xr_[i], yr_[i], zr_[i]};
    WallTouch t;
    std::int32_t e = wall_start_[i];
    for (std::size_t w = 0; w < walls_.size(); ++w)
      if (touch_wall(walls_[w], wall_offset_[w], p, p_.radius[i] + skin, t)) {
        wall_idx_[e] = std::int32_t(w);
        if (have) {
          const auto oi = perm_old[i];
          for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
            if (o_idx[q] == std::int32_t(w)) wall_shear_[e] = o_shear[q];
        }
        ++e;
      }
  }
}

void World::build_mesh_entries(const CellGrid& g, double rmax, const std::vector<std::int64_t>& perm_old) {
  // (particle, triangle) candidates from the cells each triangle's box covers.
  const std::size_t n = p_.size();
  std::vector<std::int32_t> o_start, o_mesh;
  std::vector<MeshSlot> o_slots;
  o_start.swap(mp_start_);
  o_mesh.swap(mp_mesh_);
  o_slots.swap(mp_slots_);
  std::vector<std::pair<std::int32_t, std::int32_t>> cand;  // (particle, triangle)
  const double skin = boundary_skin_;
  const double reach = rmax + skin;
  const double gx = g.lo.x + g.nx * g.h, gy = g.lo.y + g.ny * g.h, gz = g.lo.z + g.nz * g.h;
  for (std::size_t t = 0; t < tris_.size() && n > 0; ++t) {
    const Vec3 off = mesh_offset_[tri_mesh_[t]];
    const Triangle tr{tris_[t].a + off, tris_[t].b + off, tris_[t].c + off};
    const Vec3 lo{std::min({tr.a.x, tr.b.x, tr.c.x}) - reach, std::min({tr.a.y, tr.b.y, tr.c.y}) - reach,
                  std::min({tr.a.z, tr.b.z, tr.c.z}) - reach};
    const Vec3 hi{std::max({tr.a.x, tr.b.x, tr.c.x}) + reach, std::max({tr.a.y, tr.b.y, tr.c.y}) + reach,
                  std::max({tr.a.z, tr.b.z, tr.c.z}) + reach};
    if (hi.x < g.lo.x || hi.y < g.lo.y || hi.z < g.lo.z || lo.x > gx || lo.y > gy || lo.z > gz) continue;
    const int x0 = g.coord(lo.x, g.lo.x, g.nx), x1 = g.coord(hi.x, g.lo.x, g.nx);
    const int y0 = g.coord(lo.y, g.lo.y, g.ny), y1 = g.coord(hi.y, g.lo.y, g.ny);
    const int z0 = g.coord(lo.z, g.lo.z, g.nz), z1 = g.coord(hi.z, g.lo.z, g.nz);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const std::size_t c = g.cell(x, y, z);
          for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
            const std::int32_t i = g.list[k];
            const Vec3 p{xr_[i], yr_[i], zr_[i]};
            Feature f;
            const Vec3 q = closest_point_on_triangle(tr, p, f);
            const double cut = p_.radius[i] + skin;
            if (norm2(p - q) < cut * cut) cand.push_back({i, std::int32_t(t)});
          }
        }
  }
  group_mesh_entries(cand);
  if (o_start.size() != n + 1) return;
  // Carry each (particle, mesh) entry's slots over.
  for (std::size_t i = 0; i < n; ++i) {
    const auto oi = perm_old[i];
    for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1]; ++e)
      for (std::int32_t q = o_start[oi]; q < o_start[oi + 1]; ++q)
        if (o_mesh[q] == mp_mesh_[e])
          std::copy(o_slots.begin() + q * kMeshSlots, o_slots.begin() + (q + 1) * kMeshSlots,
                    mp_slots_.begin() + e * kMeshSlots);
  }
}

void World::group_mesh_entries(const std::vector<std::pair<std::int32_t, std::int32_t>>& cand) {
  // Group by particle, keeping triangle order (so mesh order) within a particle; one entry per
  // (particle, mesh) with its range of candidate triangles.
  const std::size_t n = p_.size();
  std::vector<std::int32_t> cs(n + 1, 0);
  for (auto& c : cand) ++cs[c.first + 1];
  for (std::size_t i = 0; i < n; ++i) cs[i + 1] += cs[i];
  cand_tri_.resize(cand.size());
  {
    std::vector<std::int32_t> fill(cs.begin(), cs.end() - 1);
    for (auto& c : cand) cand_tri_[fill[c.first]++] = c.second;
    for (std::size_t i = 0; i < n; ++i) std::sort(cand_tri_.begin() + cs[i], cand_tri_.begin() + cs[i + 1]);
  }
  mp_start_.assign(n + 1, 0);
  mp_mesh_.clear();
  mp_tri_begin_.clear();
  mp_tri_end_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t k = cs[i]; k < cs[i + 1]; ++k) {
      const std::int32_t m = tri_mesh_[cand_tri_[k]];
      if (k == cs[i] || m != mp_mesh_.back()) {
        mp_mesh_.push_back(m);
        mp_tri_begin_.push_back(k);
        mp_tri_end_.push_back(k);
      }
      mp_tri_end_.back() = k + 1;
    }
    mp_start_[i + 1] = std::int32_t(mp_mesh_.size());
  }
  mp_slots_.assign(mp_mesh_.size() * kMeshSlots, MeshSlot{});
  mp_out_.assign(mp_mesh_.size(), BoundaryLoad{});
}

void World::refresh_pair_damping() {
  const std::size_t n = p_.size();
  pair_damp_.assign(nbr_j_.size(), ContactLaw::Damping{});
  if (nbr_start_.size() != n + 1) return;
  const int ts = table_size_;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
      const std::size_t j = std::size_t(nbr_j_[k]);
      const int pair = p_.material[i] * ts + p_.material[j];
      if (!has_contact_[pair]) continue;
      const double inv = inv_mass_[i] + inv_mass_[j];
      const double m_eff = inv > 0 ? 1.0 / inv : p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]);
      pair_damp_[k] = ContactLaw::damping(contact_table_[pair], m_eff);
    }
}

World::SlabRun World::thread_slabs(int t, int nt) const {
  // Slab boundaries nearest to equal shares of the particles; contiguous runs, covering all.
  const int ns = int(slab_start_.size()) - 1;
  if (ns <= 0) return {0, 0};
  auto cut = [&](int k) {
    if (k <= 0) return 0;
    if (k >= nt) return ns;
    const auto target = std::int32_t(std::int64_t(slab_start_[ns]) * k / nt);
    return int(std::lower_bound(slab_start_.begin(), slab_start_.begin() + ns, target) - slab_start_.begin());
  };
  return {cut(t), cut(t + 1)};
}

World::AxisExtent World::longest_axis() const {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < xr_.size(); ++i) {
    lo = {std::min(lo.x, xr_[i]), std::min(lo.y, yr_[i]), std::min(lo.z, zr_[i])};
    hi = {std::max(hi.x, xr_[i]), std::max(hi.y, yr_[i]), std::max(hi.z, zr_[i])};
  }
  AxisExtent a{0, lo.x, hi.x - lo.x};
  if (hi.y - lo.y > a.length) a = {1, lo.y, hi.y - lo.y};
  if (hi.z - lo.z > a.length) a = {2, lo.z, hi.z - lo.z};
  return a;
}

void World::build_slabs() {
  const std::size_t n = p_.size();
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, p_.radius[i]);
  const AxisExtent along = longest_axis();
  const double* axis = along.axis == 0 ? xr_.data() : along.axis == 1 ? yr_.data() : zr_.data();
  const double a0 = along.low, len = along.length;
  const double cutoff = 2 * rmax + skin_;
  // In doubles first: a span of 1e100 m (a particle thrown far away) or NaN is no int.
  const double slabs = len / cutoff;
  const int ns = n == 0 || !(slabs >= 2) ? 1 : slabs >= 4096 ? 4096 : int(slabs);
  const double width = ns > 1 ? len / ns : 1.0;  // >= cutoff
  std::vector<std::int32_t>& slab = slab_of_;
  slab.resize(n);
  slab_start_.assign(std::size_t(ns) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = ns > 1 ? (axis[i] - a0) / width : 0;
    slab[i] = !(at > 0) ? 0 : at >= double(ns - 1) ? ns - 1 : int(at);
    ++slab_start_[slab[i] + 1];
  }
  for (int q = 0; q < ns; ++q) slab_start_[q + 1] += slab_start_[q];
  slab_rows_.resize(n);
  std::vector<std::int32_t> fill(slab_start_.begin(), slab_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) slab_rows_[fill[slab[i]]++] = std::int32_t(i);
  rebuild_bond_rows();  // which bonds can go with their slab depends on the slabs
}

void World::sort_bonds_by_owner() {
  const std::size_t nb = bonds_.i.size();
  std::vector<std::int32_t> order(nb);
  std::iota(order.begin(), order.end(), 0);
  // Ties broken by serial: a particle's bonds keep the order they were added in, so every sum
  // over them is the same as with the bonds unsorted.
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return bonds_.i[a] != bonds_.i[b] ? bonds_.i[a] < bonds_.i[b] : bonds_.serial[a] < bonds_.serial[b];
  });
  permute(bonds_.i, order);
  permute(bonds_.j, order);
  permute(bonds_.geom, order);
  permute(bonds_.forces, order);
  permute(bonds_.state, order);
  permute(bonds_.serial, order);
  if (bonds_.rupture_gap.size() == nb) permute(bonds_.rupture_gap, order);
  if (bonds_.stiffness.size() == nb) permute(bonds_.stiffness, order);
  bond_slot_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) bond_slot_[bonds_.serial[b]] = std::int32_t(b);
  bonds_unsorted_ = false;
}

BondStiffness World::bond_constants_of(std::size_t b) const {
  const int pair = p_.material[bonds_.i[b]] * table_size_ + p_.material[bonds_.j[b]];
  const ParallelBondModel& m = bond_table_[pair];
  if (!m.stiffness_from_contact) return bond_stiffness(m, bonds_.geom[b]);
  const auto& c = contact_table_[pair];
  return bond_stiffness_from_contact(m, bonds_.geom[b], ContactLaw::normal_stiffness(c), ContactLaw::shear_stiffness(c));
}

BondStiffness World::bond_constants(std::size_t b) const {
  return bonds_.stiffness.size() == bonds_.i.size() ? bonds_.stiffness[b] : bond_constants_of(b);
}

void World::rebuild_bond_rows() {
  const std::size_t n = p_.size();
  rest_dirty_ = true;  // the resting bond filter follows the slabs' bonds
  // Bonds are only ever added, so a size change means the list (and each sphere's share of its
  // water) changed; broken bonds keep their share, so a restart sees the same gaps.
  if (bonds_.rupture_gap.size() != bonds_.i.size()) {
    std::vector<std::int32_t> z(n, 0);
    for (std::size_t b = 0; b < bonds_.i.size(); ++b) ++z[bonds_.i[b]], ++z[bonds_.j[b]];
    bonds_.rupture_gap.assign(bonds_.i.size(), std::numeric_limits<double>::infinity());
    bonds_.stiffness.resize(bonds_.i.size());
    for (std::size_t b = 0; b < bonds_.i.size(); ++b) {
      const std::int32_t i = bonds_.i[b], j = bonds_.j[b];
      const ParallelBondModel& m = bond_table_[p_.material[i] * table_size_ + p_.material[j]];
      bonds_.stiffness[b] = bond_constants_of(b);
      if (!(m.rupture_moisture_by_mass > 0)) continue;
      const double water_i = m.rupture_moisture_by_mass * p_.mass[i] / kWaterDensityKgPerM3;
      const double water_j = m.rupture_moisture_by_mass * p_.mass[j] / kWaterDensityKgPerM3;
      bonds_.rupture_gap[b] = liquid_bridge_rupture_gap(water_i / z[i] + water_j / z[j]);
    }
  }
  if (bonds_unsorted_) sort_bonds_by_owner();
  const bool slabs = slab_of_.size() == n;
  bond_own_start_.assign(n + 1, 0);
  bond_leftover_.clear();
  auto crosses = [&](std::size_t b) { return !slabs || std::abs(slab_of_[bonds_.i[b]] - slab_of_[bonds_.j[b]]) > 1; };
  for (std::size_t b = 0; b < bonds_.i.size(); ++b)
    if (!crosses(b)) ++bond_own_start_[bonds_.i[b] + 1];
  for (std::size_t i = 0; i < n; ++i) bond_own_start_[i + 1] += bond_own_start_[i];
  bond_own_.resize(bond_own_start_[n]);
  std::vector<std::int32_t> fill(bond_own_start_.begin(), bond_own_start_.end() - 1);
  for (std::size_t b = 0; b < bonds_.i.size(); ++b) {
    if (crosses(b)) bond_leftover_.push_back(std::int32_t(b));
    else bond_own_[fill[bonds_.i[b]]++] = std::int32_t(b);
  }
  slab_bond_start_.assign(slab_start_.size(), 0);
  slab_bonds_.clear();
  if (slabs) {
    slab_bonds_.reserve(bond_own_.size());
    for (std::size_t q = 0; q + 1 < slab_start_.size(); ++q) {
      for (std::int32_t r = slab_start_[q]; r < slab_start_[q + 1]; ++r) {
        const std::int32_t i = slab_rows_[r];
        slab_bonds_.insert(slab_bonds_.end(), bond_own_.begin() + bond_own_start_[i],
                           bond_own_.begin() + bond_own_start_[i + 1]);
      }
      slab_bond_start_[q + 1] = std::int32_t(slab_bonds_.size());
    }
  }
  // The leftovers are summed serially in the order the bonds were added.
  std::sort(bond_leftover_.begin(), bond_leftover_.end(),
            [&](std::int32_t a, std::int32_t b) { return bonds_.serial[a] < bonds_.serial[b]; });
}

}  // namespace furrow::simlink
