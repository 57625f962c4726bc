#include "cell_trim.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

#include "parallel.hpp"
#include "trim.hpp"

namespace ncsg {

bool CellGrid::range(int k, double a, double b, int32_t& i0, int32_t& i1) const {
  if (b < lo[k] || a > hi[k]) return false;
  double f0 = std::floor((a - lo[k]) / h[k]), f1 = std::floor((b - lo[k]) / h[k]);
  i0 = static_cast<int32_t>(std::clamp(f0, 0.0, double(n[k] - 1)));
  i1 = static_cast<int32_t>(std::clamp(f1, 0.0, double(n[k] - 1)));
  while (i0 > 0 && bound(k, i0) >= a) --i0;            // cell i0 - 1 still reaches a
  while (i0 < n[k] - 1 && bound(k, i0 + 1) < a) ++i0;  // cell i0 ends before a
  while (i1 < n[k] - 1 && bound(k, i1 + 1) <= b) ++i1;
  while (i1 > 0 && bound(k, i1) > b) --i1;
  return i0 <= i1;
}

namespace {

constexpr uint8_t kFree = 0, kTouched = 1, kOut = 2, kIn = 3;
constexpr int kMaxKillerNodes = 16;
constexpr int kMaxOutsideFills = 4;        // cells outside a primitive's range, per node
constexpr double kCellsPerTriangle = 8.0;  // grid resolution
constexpr int64_t kMaxCells = int64_t(1) << 22;

using Grid = CellGrid;

struct Range {
  int32_t lo[3], hi[3];
  int32_t len(int k) const { return hi[k] - lo[k] + 1; }
  int64_t cells() const { return int64_t(len(0)) * len(1) * len(2); }
};

bool box_range(const Grid& g, const Box& b, Range& r) {
  for (int k = 0; k < 3; ++k)
    if (!g.range(k, b.lo[k], b.hi[k], r.lo[k], r.hi[k])) return false;
  return true;
}

// Whether the plane of triangle t may meet a cell: false only if the cell's centre is farther
// from the plane than its half-extent along the normal by more than the rounding error of that
// test (a degree-3 polynomial in coordinates bounded by g.mag). A filter: "may meet" too often.
struct PlaneFilter {
  double a[3], nrm[3], reach;
  PlaneFilter(const Grid& g, const Soup& soup, int32_t t) {
    const int32_t* v = soup.tv(t);
    const double *p = soup.vp(v[0]), *b = soup.vp(v[1]), *c = soup.vp(v[2]);
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = p[k];
      e1[k] = b[k] - p[k];
      e2[k] = c[k] - p[k];
    }
    nrm[0] = e1[1] * e2[2] - e1[2] * e2[1];
    nrm[1] = e1[2] * e2[0] - e1[0] * e2[2];
    nrm[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const double M = g.mag;
    const double tol = 2048.0 * std::numeric_limits<double>::epsilon() * M * M * M;
    double half[3];
    for (int k = 0; k < 3; ++k) half[k] = 0.5 * g.h[k] * (1.0 + 1e-9);
    reach = half[0] * std::fabs(nrm[0]) + half[1] * std::fabs(nrm[1]) + half[2] * std::fabs(nrm[2]) + tol;
  }
  // d: the cell's centre minus a (cell_delta)
  bool may_meet(double dx, double dy, double dz) const {
    return std::fabs(nrm[0] * dx + nrm[1] * dy + nrm[2] * dz) <= reach;
  }
};

double cell_centre(const Grid& g, int k, int32_t i) { return 0.5 * (g.bound(k, i) + g.bound(k, i + 1)); }

// Calls fn(i, j, k) for the cells of t's box that t's plane may meet (PlaneFilter), until fn
// returns true. Returns the number of cells passed to fn.
template <class F>
int64_t triangle_cells(const Grid& g, const Soup& soup, int32_t t, F&& fn) {
  Range r;
  if (!box_range(g, soup.tri_box[t], r)) return 0;
  const PlaneFilter pf(g, soup, t);
  int64_t seen = 0;
  for (int32_t kk = r.lo[2]; kk <= r.hi[2]; ++kk) {
    const double cz = cell_centre(g, 2, kk) - pf.a[2];
    for (int32_t jj = r.lo[1]; jj <= r.hi[1]; ++jj) {
      const double cy = cell_centre(g, 1, jj) - pf.a[1];
      for (int32_t ii = r.lo[0]; ii <= r.hi[0]; ++ii) {
        if (!pf.may_meet(cell_centre(g, 0, ii) - pf.a[0], cy, cz)) continue;
        ++seen;
        if (fn(ii, jj, kk)) return seen;
      }
    }
  }
  return seen;
}

struct Killer {
  int32_t prim;
  uint8_t label;  // kOut or kIn: the label that forces the node
  int32_t node;   // index into the kill bitsets
};

}  // namespace

bool cell_trim(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
               std::vector<uint8_t>& dead, CellTrimStats& stats, int threads, KillGrid* kills) {
  const int np = soup.n_prims;
  if (np < 2) return true;
  // killers: (Q, label) forcing a node; the most used nodes get a bitset of killed cells
  std::vector<std::pair<int32_t, int32_t>> forced;  // (node, count)
  std::vector<std::array<int32_t, 2>> anc(np);
  for (int32_t q = 0; q < np; ++q)
    for (int e = 0; e < 2; ++e) {
      anc[q][e] = tree.forced_ancestor(q, e == 1);
      if (anc[q][e] < 0) continue;
      auto it = std::find_if(forced.begin(), forced.end(), [&](auto& f) { return f.first == anc[q][e]; });
      if (it == forced.end()) forced.push_back({anc[q][e], 1});
      else ++it->second;
    }
  if (forced.empty()) return true;
  std::stable_sort(forced.begin(), forced.end(), [](auto& x, auto& y) { return x.second > y.second; });
  if (static_cast<int>(forced.size()) > kMaxKillerNodes) forced.resize(kMaxKillerNodes);
  const int nk = static_cast<int>(forced.size());
  std::vector<Killer> killers;
  for (int32_t q = 0; q < np; ++q)
    for (int e = 0; e < 2; ++e)
      for (int i = 0; i < nk; ++i)
        if (anc[q][e] == forced[i].first) killers.push_back({q, e ? kIn : kOut, i});
  // the node masks of every primitive: which kill bitsets apply to it
  std::vector<uint32_t> applies(np, 0);
  int64_t candidates = 0;
  for (int32_t p = 0; p < np; ++p) {
    for (int i = 0; i < nk; ++i)
      if (tree.leaves_under(p, forced[i].first)) applies[p] |= 1u << i;
    if (applies[p])
      for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t) candidates += !dead[t];
  }
  if (candidates == 0) return true;

  Grid g;
  Box world = Box::empty();
  for (int p = 0; p < np; ++p) world.add(soup.prim_box[p]);
  double vol = 1, ext[3], emax = 0;
  for (int k = 0; k < 3; ++k) {
    ext[k] = world.hi[k] - world.lo[k];
    emax = std::max(emax, ext[k]);
    g.mag = std::max(g.mag, std::max(std::fabs(world.lo[k]), std::fabs(world.hi[k])));
  }
  if (!(emax > 0)) return false;
  const int64_t target =
      std::clamp<int64_t>(static_cast<int64_t>(kCellsPerTriangle * soup.n_tris()), 64, kMaxCells);
  for (int k = 0; k < 3; ++k) vol *= std::max(ext[k], emax * 1e-3);
  double h = std::cbrt(vol / double(target));
  // cells far below the coordinates' magnitude would make the error bounds meaningless
  if (!(h > 1e-6 * g.mag)) return false;
  for (int k = 0; k < 3; ++k) {
    g.lo[k] = world.lo[k];
    g.hi[k] = world.hi[k];
    g.n[k] = static_cast<int32_t>(std::clamp(std::ceil(ext[k] / h), 1.0, 1e6));
    g.h[k] = std::max(ext[k], h) / g.n[k];
    if (ext[k] == 0) g.hi[k] = g.lo[k] + g.h[k];
  }
  g.mag = std::max({g.mag, g.h[0], g.h[1], g.h[2], emax});
  if (g.cells() > 4 * kMaxCells) return false;
  stats.cells = g.cells();
  stats.killer_nodes = nk;

  const int64_t nwords = (g.cells() + 63) / 64;
  // one bitset per forced node, node i at words [i * nwords, (i + 1) * nwords); zeroed
  // (value-initialized atomics)
  std::vector<std::atomic<uint64_t>> kill(static_cast<size_t>(nk) * nwords);
  double reach = 0, slack = 0;
  ray_scale(soup, reach, slack);

  // cells outside a primitive's range are outside it: filled for a few outside-killers only
  std::vector<int> outside_fills(nk, 0);
  std::vector<uint8_t> fill_outside(killers.size(), 0);
  for (size_t i = 0; i < killers.size(); ++i)
    if (killers[i].label == kOut && outside_fills[killers[i].node] < kMaxOutsideFills) {
      ++outside_fills[killers[i].node];
      fill_outside[i] = 1;
    }

  std::atomic<int64_t> rays{0};
  auto set = [&](int node, int64_t cell) {
    kill[node * nwords + (cell >> 6)].fetch_or(uint64_t(1) << (cell & 63), std::memory_order_relaxed);
  };
  // label the cells of each killer's range and set the killed ones
  parallel_for(static_cast<int64_t>(killers.size()), threads, [&](int64_t ki) {
    const Killer& K = killers[ki];
    const int32_t Q = K.prim;
    Range r;
    if (!box_range(g, soup.prim_box[Q], r)) return;
    if (fill_outside[ki]) {
      for (int32_t k = 0; k < g.n[2]; ++k)
        for (int32_t j = 0; j < g.n[1]; ++j)
          for (int32_t i = 0; i < g.n[0]; ++i)
            if (i < r.lo[0] || i > r.hi[0] || j < r.lo[1] || j > r.hi[1] || k < r.lo[2] || k > r.hi[2])
              set(K.node, g.id(i, j, k));
    }
    const int32_t L0 = r.len(0), L1 = r.len(1), L2 = r.len(2);
    auto local = [&](int32_t i, int32_t j, int32_t k) {
      return (int64_t(k - r.lo[2]) * L1 + (j - r.lo[1])) * L0 + (i - r.lo[0]);
    };
    std::vector<uint8_t> lab(static_cast<size_t>(r.cells()), kFree);
    for (int32_t t = soup.prim_tbegin[Q]; t < soup.prim_tbegin[Q + 1]; ++t)
      triangle_cells(g, soup, t, [&](int32_t i, int32_t j, int32_t k) {
        lab[local(i, j, k)] = kTouched;
        return false;
      });
    std::vector<int64_t> comp, stack;
    for (int64_t s = 0; s < static_cast<int64_t>(lab.size()); ++s) {
      if (lab[s] != kFree) continue;
      comp.clear();
      stack.assign(1, s);
      lab[s] = kOut;  // provisional: visited
      bool reaches_out = false;
      while (!stack.empty()) {
        int64_t c = stack.back();
        stack.pop_back();
        comp.push_back(c);
        int32_t x[3] = {int32_t(c % L0), int32_t((c / L0) % L1), int32_t(c / (int64_t(L0) * L1))};
        const int32_t len[3] = {L0, L1, L2};
        const int64_t step[3] = {1, L0, int64_t(L0) * L1};
        for (int k = 0; k < 3; ++k)
          for (int d = -1; d <= 1; d += 2) {
            int32_t y = x[k] + d;
            if (y < 0 || y >= len[k]) {
              reaches_out = true;  // the next cell misses Q's box: outside Q
              continue;
            }
            int64_t nb = c + d * step[k];
            if (lab[nb] != kFree) continue;
            lab[nb] = kOut;
            stack.push_back(nb);
          }
      }
      uint8_t label = kOut;
      if (!reaches_out) {
        int64_t c = comp[0];
        int32_t i = r.lo[0] + int32_t(c % L0), j = r.lo[1] + int32_t((c / L0) % L1),
                k = r.lo[2] + int32_t(c / (int64_t(L0) * L1));
        double o[3] = {0.5 * (g.bound(0, i) + g.bound(0, i + 1)), 0.5 * (g.bound(1, j) + g.bound(1, j + 1)),
                       0.5 * (g.bound(2, k) + g.bound(2, k + 1))};
        rays.fetch_add(1, std::memory_order_relaxed);
        label = ray_enclosed(soup, bvhs[Q], o, reach, slack) ? kIn : kOut;
      }
      for (int64_t c : comp) lab[c] = label;
      if (label != K.label) continue;
      for (int64_t c : comp) {
        int32_t i = r.lo[0] + int32_t(c % L0), j = r.lo[1] + int32_t((c / L0) % L1),
                k = r.lo[2] + int32_t(c / (int64_t(L0) * L1));
        set(K.node, g.id(i, j, k));
      }
    }
  });
  stats.rays = rays.load();

  // a live triangle whose every cell is killed for its primitive is dead
  std::vector<int64_t> made(np, 0);
  parallel_for(np, threads, [&](int64_t pp) {
    const int32_t P = static_cast<int32_t>(pp);
    const uint32_t mask = applies[P];
    if (!mask) return;
    for (int32_t t = soup.prim_tbegin[P]; t < soup.prim_tbegin[P + 1]; ++t) {
      if (dead[t]) continue;
      bool all = true;
      int64_t seen = triangle_cells(g, soup, t, [&](int32_t i, int32_t j, int32_t k) {
        int64_t c = g.id(i, j, k);
        bool killed = false;
        for (uint32_t m = mask; m && !killed; m &= m - 1) {
          int node = __builtin_ctz(m);
          killed = (kill[node * nwords + (c >> 6)].load(std::memory_order_relaxed) >> (c & 63)) & 1;
        }
        all = killed;
        return !killed;  // one live cell keeps t
      });
      if (all && seen > 0) {
        dead[t] = 1;
        ++made[P];
      }
    }
  });
  for (int64_t m : made) stats.dead_triangles += m;
  if (kills) {
    kills->g_ = g;
    kills->nwords_ = nwords;
    kills->bits_.resize(kill.size());
    for (size_t i = 0; i < kill.size(); ++i) kills->bits_[i] = kill[i].load(std::memory_order_relaxed);
    kills->applies_ = applies;
  }
  return true;
}

namespace {
// the cells of segments are visited in boxes of at most this many cells (longer segments
// are split in halves), so a long segment costs about its length in cells
constexpr int64_t kSegmentBoxCells = 64;
constexpr int kMaxSegmentSplits = 12;

Box mid_box(const Box& a, const Box& b) {  // contains the midpoints of a and b, rounded out
  Box m;
  for (int k = 0; k < 3; ++k) {
    m.lo[k] = std::nextafter(0.5 * a.lo[k] + 0.5 * b.lo[k], -HUGE_VAL);
    m.hi[k] = std::nextafter(0.5 * a.hi[k] + 0.5 * b.hi[k], HUGE_VAL);
  }
  return m;
}
}  // namespace

// b: a box holding every point of the segment between a point of box a and one of box c.
bool KillGrid::box_killed(const Soup& soup, uint32_t mask, const Box& b, int32_t f, int32_t g,
                          int depth, const Box& a, const Box& c) const {
  Range r;
  if (!box_range(g_, b, r)) return false;
  if (r.cells() > kSegmentBoxCells && depth < kMaxSegmentSplits) {
    Box m = mid_box(a, c), b1 = a, b2 = m;
    b1.add(m);
    b2.add(c);
    return box_killed(soup, mask, b1, f, g, depth + 1, a, m) &&
           box_killed(soup, mask, b2, f, g, depth + 1, m, c);
  }
  if (r.cells() > 64 * kSegmentBoxCells) return false;  // (degenerate boxes: not worth it)
  const PlaneFilter pf(g_, soup, f), pg(g_, soup, g);
  int64_t seen = 0;
  for (int32_t kk = r.lo[2]; kk <= r.hi[2]; ++kk) {
    const double cz = cell_centre(g_, 2, kk);
    for (int32_t jj = r.lo[1]; jj <= r.hi[1]; ++jj) {
      const double cy = cell_centre(g_, 1, jj);
      for (int32_t ii = r.lo[0]; ii <= r.hi[0]; ++ii) {
        const double cx = cell_centre(g_, 0, ii);
        if (!pf.may_meet(cx - pf.a[0], cy - pf.a[1], cz - pf.a[2]) ||
            !pg.may_meet(cx - pg.a[0], cy - pg.a[1], cz - pg.a[2]))
          continue;
        ++seen;
        if (!killed_cell(mask, g_.id(ii, jj, kk))) return false;
      }
    }
  }
  return seen > 0;
}

bool KillGrid::segment_killed(const Soup& soup, int32_t P, const Box& a, const Box& b, int32_t f,
                              int32_t g) const {
  if (empty() || !applies_[P]) return false;
  Box s = a;
  s.add(b);
  return box_killed(soup, applies_[P], s, f, g, 0, a, b);
}

}  // namespace ncsg
