// The neighbour build: the cell grid, the sphere pairs within the skin (a half list, with the
// contact law's history carried over from the old list), the slabs the force passes are
// scheduled by, and World::rebuild, which also has the bond rows and the wall and mesh entries
// follow. The neighbour list's part of the checkpoint.
#include "furrow/dem/neighbour_list.hpp"

#include <numeric>

#include "checkpoint_io.hpp"
#include "furrow/h5/h5.hpp"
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

// ---------------------------------------------------------------- the neighbour list

void NeighbourList::resolve_skins(double pair_user, double boundary_user, const std::vector<double>& radius) {
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : radius) rmin = std::min(rmin, r);
  skin_ = pair_user > 0 ? pair_user : (std::isfinite(rmin) ? 0.2 * rmin : 1e-3);
  boundary_skin_ = boundary_user > 0 ? boundary_user : skin_;
}

void NeighbourList::append_position(Vec3 x) {
  xr_.push_back(x.x);
  yr_.push_back(x.y);
  zr_.push_back(x.z);
}

void NeighbourList::take_positions(const Particles& p) {
  xr_ = p.x;
  yr_ = p.y;
  zr_ = p.z;
}

void NeighbourList::permute_positions(const std::vector<std::int32_t>& order) {
  permute(xr_, order);
  permute(yr_, order);
  permute(zr_, order);
}

void NeighbourList::swap_pairs(NeighbourList& other) {
  start_.swap(other.start_);
  partner_.swap(other.partner_);
  history_.swap(other.history_);
}

void NeighbourList::build(const CellGrid& g, const std::vector<double>& radius, std::vector<HotPos>& search) {
  const std::size_t n = radius.size();
  // What the search reads of each candidate, interleaved: one cache line a candidate, not four.
  search.resize(n);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) search[i] = {xr_[i], yr_[i], zr_[i], radius[i]};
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
  start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] = start_[i] + count[i];
  partner_.resize(start_[n]);
  for (int t = 0; t < used_threads; ++t)
    std::copy(local[t].begin(), local[t].end(), partner_.begin() + start_[chunk_begin[t]]);
  history_.assign(partner_.size(), ContactLaw::History{});
}

void NeighbourList::carry_history(const NeighbourList& old, const std::vector<std::int64_t>& perm_old) {
  const std::size_t n = start_.size() - 1;
  const std::int32_t* old_start = old.start_.data();
  const std::int32_t* old_j = old.partner_.data();
  const ContactLaw::History* old_history = old.history_.data();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
      const std::size_t j = partner_[k];
      std::int64_t a = perm_old[i], b = perm_old[j];
      if (a > b) std::swap(a, b);
      for (std::int32_t q = old_start[a]; q < old_start[a + 1]; ++q)
        if (old_j[q] == b) {
          history_[k] = old_history[q];
          break;
        }
    }
  }
}

void NeighbourList::refresh_damping(const Particles& p, const MaterialTable& m) {
  const std::size_t n = p.size();
  damping_.assign(partner_.size(), ContactLaw::Damping{});
  if (start_.size() != n + 1) return;
  const int ts = m.size();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
      const std::size_t j = std::size_t(partner_[k]);
      const int pair = p.material[i] * ts + p.material[j];
      if (!m.has_contact(pair)) continue;
      const double inv = p.inv_mass[i] + p.inv_mass[j];
      const double m_eff = inv > 0 ? 1.0 / inv : p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
      damping_[k] = ContactLaw::damping(m.contact_at(pair), m_eff);
    }
}

void NeighbourList::add_row_energy(std::size_t i, const Particles& p, const MaterialTable& m, double& e) const {
  if (start_.size() != p.size() + 1) return;  // not built yet (nothing stepped): no contact listed
  const int ts = m.size();
  const Vec3 xi{p.x[i], p.y[i], p.z[i]};
  for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
    const std::int32_t j = partner_[k];
    const int pair = p.material[i] * ts + p.material[j];
    if (!m.has_contact(pair)) continue;
    const auto& c = m.contact_at(pair);
    const double ov = p.radius[i] + p.radius[j] - norm(Vec3{p.x[j], p.y[j], p.z[j]} - xi);
    if (ov > 0) e += ContactLaw::normal_energy(c, ov);
    e += ContactLaw::history_energy(c, history_[k]);
  }
}

void NeighbourList::save(const h5::Group& root, const h5::Group& particles) const {
  root.set_attr("skin_m", skin_);
  root.set_attr("boundary_skin_m", boundary_skin_);
  root.set_attr("rebuilds", std::int64_t(builds_));
  particles.write("xr", xr_);
  particles.write("yr", yr_);
  particles.write("zr", zr_);
  const auto N = root.create_group("neighbours");
  N.write("start", start_);
  N.write("j", partner_);
  N.write("shear", checkpoint_io::flat(history_));
}

void NeighbourList::load(const h5::Group& root, const h5::Group& particles, const Particles& p, const MaterialTable& m) {
  const auto where = root.where();
  const std::size_t n = p.size();
  skin_ = root.attr_double("skin_m");
  boundary_skin_ = root.has_attr("boundary_skin_m") ? root.attr_double("boundary_skin_m") : skin_;
  builds_ = std::size_t(root.attr_int("rebuilds"));
  const std::pair<const char*, std::vector<double>*> cols[] = {{"xr", &xr_}, {"yr", &yr_}, {"zr", &zr_}};
  for (const auto& [name, v] : cols) {
    *v = particles.read_doubles(name);
    if (v->size() != n) throw Error(where + "/particles/" + name + ": wrong length");
  }
  const auto N = root.open_group("neighbours");
  start_ = N.read_int32("start");
  partner_ = N.read_int32("j");
  history_ = checkpoint_io::unflat_history<ContactLaw::History>(N.read_doubles("shear"), partner_.size(), "neighbours/shear");
  if (start_.size() != n + 1)
    throw Error(where + "/neighbours: inconsistent sizes");
  for (auto j : partner_)
    if (j < 0 || std::size_t(j) >= n) throw Error(where + "/neighbours: partner index out of range");
  refresh_damping(p, m);  // derived from the masses and models, so not stored
}

// ---------------------------------------------------------------- slabs

Slabs::Run Slabs::thread_run(int t, int nt) const {
  // Slab boundaries nearest to equal shares of the particles; contiguous runs, covering all.
  const int ns = count();
  if (ns <= 0) return {0, 0};
  auto cut = [&](int k) {
    if (k <= 0) return 0;
    if (k >= nt) return ns;
    const auto target = std::int32_t(std::int64_t(start_[ns]) * k / nt);
    return int(std::lower_bound(start_.begin(), start_.begin() + ns, target) - start_.begin());
  };
  return {cut(t), cut(t + 1)};
}

Slabs::Extent Slabs::longest_axis(const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<double>& z) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < x.size(); ++i) {
    lo = {std::min(lo.x, x[i]), std::min(lo.y, y[i]), std::min(lo.z, z[i])};
    hi = {std::max(hi.x, x[i]), std::max(hi.y, y[i]), std::max(hi.z, z[i])};
  }
  Extent a{0, lo.x, hi.x - lo.x};
  if (hi.y - lo.y > a.length) a = {1, lo.y, hi.y - lo.y};
  if (hi.z - lo.z > a.length) a = {2, lo.z, hi.z - lo.z};
  return a;
}

void Slabs::build(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                  double cutoff) {
  const std::size_t n = x.size();
  const Extent along = longest_axis(x, y, z);
  const double* axis = along.axis == 0 ? x.data() : along.axis == 1 ? y.data() : z.data();
  const double a0 = along.low, len = along.length;
  // In doubles first: a span of 1e100 m (a particle thrown far away) or NaN is no int.
  const double slabs = len / cutoff;
  const int ns = n == 0 || !(slabs >= 2) ? 1 : slabs >= 4096 ? 4096 : int(slabs);
  const double width = ns > 1 ? len / ns : 1.0;  // >= cutoff
  of_.resize(n);
  start_.assign(std::size_t(ns) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = ns > 1 ? (axis[i] - a0) / width : 0;
    of_[i] = !(at > 0) ? 0 : at >= double(ns - 1) ? ns - 1 : int(at);
    ++start_[of_[i] + 1];
  }
  for (int q = 0; q < ns; ++q) start_[q + 1] += start_[q];
  rows_.resize(n);
  std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) rows_[fill[of_[i]]++] = std::int32_t(i);
}

// ---------------------------------------------------------------- the world's rebuild

void World::rebuild() {
  const std::size_t n = p_.size();
  nbrs_.count_build();
  resting_.mark_dirty();  // new rows: which of them have nothing to evaluate is made anew
  scratch_->filled_held.clear();
  nbrs_.take_positions(p_);
  double rmax = 0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  const double cutoff = 2 * rmax + nbrs_.skin();
  std::vector<std::int64_t> perm_old(n);
  std::iota(perm_old.begin(), perm_old.end(), 0);
  const int sort_interval = settings_.sort_interval;
  if (sort_interval > 0 && (nbrs_.builds() - 1) % std::size_t(sort_interval) == 0 && n > 0) {
    // Sort particles by cell so that neighbours sit close in memory, with the slabs' axis (the
    // packing's longest) as the slowest-varying key: each slab, and so each thread's run of
    // slabs, is then one stretch of memory.
    const double* c[3] = {nbrs_.xr().data(), nbrs_.yr().data(), nbrs_.zr().data()};
    const int axis = Slabs::longest_axis(nbrs_.xr(), nbrs_.yr(), nbrs_.zr()).axis;
    if (axis != 2) std::swap(c[axis], c[2]);
    CellGrid g;
    g.build(c[0], c[1], c[2], n, cutoff);
    p_.permute(g.list);
    nbrs_.permute_positions(g.list);
    resting_.permute(g.list);
    bonds_.renumber(g.list);
    for (std::size_t k = 0; k < n; ++k) perm_old[k] = g.list[k];
  }
  CellGrid g;
  g.build(nbrs_.xr().data(), nbrs_.yr().data(), nbrs_.zr().data(), n, cutoff);
  // Keep the old list to carry the histories over (matched by partner).
  NeighbourList old;
  old.swap_pairs(nbrs_);
  nbrs_.build(g, p_.radius, scratch_->search_pos);
  nbrs_.refresh_damping(p_, materials_);
  slabs_.build(nbrs_.xr(), nbrs_.yr(), nbrs_.zr(), cutoff);
  bonds_.rebuild_rows(p_, materials_, slabs_);  // which bonds can go with their slab depends on the slabs
  if (old.built_for(n)) nbrs_.carry_history(old, perm_old);
  const double bskin = nbrs_.boundary_skin();
  bounds_.walls.build_entries(nbrs_.xr(), nbrs_.yr(), nbrs_.zr(), p_.radius, bskin, perm_old);
  bounds_.meshes.build_entries(g, nbrs_.xr(), nbrs_.yr(), nbrs_.zr(), p_.radius, rmax, bskin, perm_old);
  bounds_.mark_reference();
  resting_.mark_still_at_build();
}

}  // namespace furrow::simlink
