#include "cell_trim.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

#include "parallel.hpp"
#include "predicates.hpp"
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
constexpr int64_t kLiveHullCells = 64;     // live boxes narrowed for triangles spanning more
constexpr int32_t kEdgeFilterRow = 8;      // rows narrowed by the edges from this many cells,
constexpr double kEdgeFilterFill = 0.2;    // for triangles covering at most this part of their box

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
    if (nrm[0] != 0) {
      inv_n0 = 1.0 / nrm[0];
      inv_h0 = 1.0 / g.h[0];
      inv_cell = inv_h0 / std::fabs(nrm[0]);
    }
  }
  double inv_n0 = 0, inv_h0 = 0, inv_cell = 0;  // 1 / nrm[0], 1 / h[0], 1 / (|nrm[0]| h[0])
  // d: the cell's centre minus a (cell_delta)
  bool may_meet(double dx, double dy, double dz) const {
    return std::fabs(nrm[0] * dx + nrm[1] * dy + nrm[2] * dz) <= reach;
  }
  // Narrows [i0, i1] to the cells of the row at centre offsets (cy, cz) from a that may pass
  // may_meet: the test is linear in the cell's centre along x, so outside the interval of x
  // where it holds, widened by far more than the rounding error of both computations, no cell
  // passes. (The cells are still tested one by one: the same cells as a scan of the whole
  // row, found in time proportional to the cells the plane crosses.)
  // (by reciprocals, computed once per triangle: a quotient's rounding differs from a
  // product's by an ulp, far inside the margin)
  void row(const Grid& g, double cy, double cz, int32_t& i0, int32_t& i1) const {
    if (nrm[0] == 0 || i0 > i1) return;
    const double d = nrm[1] * cy + nrm[2] * cz;
    double x0 = (-reach - d) * inv_n0, x1 = (reach - d) * inv_n0;
    if (x0 > x1) std::swap(x0, x1);
    const double err = 1e-9 * (std::fabs(nrm[1] * cy) + std::fabs(nrm[2] * cz) + reach +
                               std::fabs(nrm[0]) * 4.0 * g.mag);
    const double margin = 2.0 + err * inv_cell;
    const double f0 = std::floor((a[0] + x0 - g.lo[0]) * inv_h0 - 0.5 - margin);
    const double f1 = std::ceil((a[0] + x1 - g.lo[0]) * inv_h0 - 0.5 + margin);
    if (!(f0 <= f1)) return;  // (not finite: keep the whole row)
    if (f0 > i0) i0 = f0 > i1 ? i1 + 1 : static_cast<int32_t>(f0);
    if (f1 < i1) i1 = f1 < i0 ? i0 - 1 : static_cast<int32_t>(f1);
  }
};

double cell_centre(const Grid& g, int k, int32_t i) { return 0.5 * (g.bound(k, i) + g.bound(k, i + 1)); }

// Whether a cell may meet the triangle itself, not only its plane, along a row of cells in x:
// in the projection dropping the triangle's dominant axis k (1 or 2; the rows run in x, so
// for k = 0 PlaneFilter::row already leaves a cell or two), a cell meets the triangle only if
// its projection is not strictly outside any of the three edges' half-planes. For a row at a
// fixed centre in the other projected axis o, each edge bounds the cells' centres in x on
// one side; the interval is widened by far more than the rounding error of the computation
// (which involves the coordinates' magnitude, g.mag), and by two cells. Slivers of cap fans
// span boxes many times their area: their rows shrink to the cells they cross.
struct EdgeFilter {
  bool on = false;
  int o = 1;
  double nx[3], no[3], ex[3], eo[3];  // per edge: f = nx (x - ex) + no (y_o - eo) >= 0 inside
  EdgeFilter(const Grid& g, const Soup& soup, int32_t t, const Range& r) {
    if (r.len(0) < kEdgeFilterRow) return;  // (short rows: the filter costs more than it saves)
    const int32_t* v = soup.tv(t);
    const double* P[3] = {soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2])};
    const int k = dominant_axis(P[0], P[1], P[2]);
    if (k == 0) return;
    o = 3 - k;
    const double area = (P[1][0] - P[0][0]) * (P[2][o] - P[0][o]) - (P[1][o] - P[0][o]) * (P[2][0] - P[0][0]);
    const double M = g.mag;
    if (!(std::fabs(area) > 1e-6 * M * M)) return;  // (nearly degenerate projection: no filter)
    // (only for slivers, whose projection covers a small part of their box: for others the
    // rows lose a cell or two, which costs more than it saves)
    const Box& b = soup.tri_box[t];
    if (std::fabs(area) > 2 * kEdgeFilterFill * (b.hi[0] - b.lo[0]) * (b.hi[o] - b.lo[o])) return;
    const double sgn = area > 0 ? 1.0 : -1.0;
    for (int e = 0; e < 3; ++e) {
      const double *a = P[e], *b = P[(e + 1) % 3];
      nx[e] = -sgn * (b[o] - a[o]);
      no[e] = sgn * (b[0] - a[0]);
      ex[e] = a[0];
      eo[e] = a[o];
    }
    on = true;
  }
  // narrows [i0, i1] for the row whose cells' centres are at co along o
  void row(const Grid& g, double co, int32_t& i0, int32_t& i1) const {
    if (!on || i0 > i1) return;
    const double hx = 0.5 * g.h[0], ho = 0.5 * g.h[o], M = g.mag;
    for (int e = 0; e < 3 && i0 <= i1; ++e) {
      // max over the cell of f = nx (cx - ex) + |nx| hx + no (co - eo) + |no| ho >= 0
      const double rest = no[e] * (co - eo[e]) + std::fabs(no[e]) * ho + std::fabs(nx[e]) * hx;
      const double err = 1e-9 * (std::fabs(rest) + std::fabs(nx[e]) * 4.0 * M) + 1e-12 * M * M;
      if (nx[e] == 0) {  // (an edge along x bounds the whole row)
        if (rest + err < 0) i1 = i0 - 1;
        continue;
      }
      const double x = ex[e] - rest / nx[e];  // f's bound on the centre: cx >= x (nx > 0)
      const double margin = 2.0 + err / (std::fabs(nx[e]) * g.h[0]);
      const double f = (x - g.lo[0]) / g.h[0] - 0.5;
      if (!std::isfinite(f)) continue;
      if (nx[e] > 0) {
        const double f0 = std::floor(f - margin);
        if (f0 > i0) i0 = f0 > i1 ? i1 + 1 : static_cast<int32_t>(f0);
      } else {
        const double f1 = std::ceil(f + margin);
        if (f1 < i1) i1 = f1 < i0 ? i0 - 1 : static_cast<int32_t>(f1);
      }
    }
  }
};

// Calls fn(i, j, k) for the cells of t's box that t's plane may meet (PlaneFilter), until fn
// returns true. Returns the number of cells passed to fn.
template <class F>
int64_t triangle_cells(const Grid& g, const Soup& soup, int32_t t, F&& fn) {
  Range r;
  if (!box_range(g, soup.tri_box[t], r)) return 0;
  const PlaneFilter pf(g, soup, t);
  const EdgeFilter ef(g, soup, t, r);
  int64_t seen = 0;
  for (int32_t kk = r.lo[2]; kk <= r.hi[2]; ++kk) {
    const double zc = cell_centre(g, 2, kk), cz = zc - pf.a[2];
    for (int32_t jj = r.lo[1]; jj <= r.hi[1]; ++jj) {
      const double yc = cell_centre(g, 1, jj), cy = yc - pf.a[1];
      int32_t i0 = r.lo[0], i1 = r.hi[0];
      pf.row(g, cy, cz, i0, i1);
      ef.row(g, ef.o == 1 ? yc : zc, i0, i1);
      for (int32_t ii = i0; ii <= i1; ++ii) {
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
               std::vector<uint8_t>& dead, CellTrimStats& stats, int threads, KillGrid* kills,
               const std::vector<Box>* rel) {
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
  // The grid's domain: where a triangle of a primitive it serves can matter (its relevance
  // box, relevance.hpp, within its own box). Outside the domain every such primitive is
  // irrelevant, so cells are spent only there.
  Box dom = world;
  if (rel) {
    Box d = Box::empty();
    for (int32_t p = 0; p < np; ++p)
      if (applies[p]) d.add(box_meet((*rel)[p], soup.prim_box[p]));
    dom = box_meet(d, world);
    if (!(dom.lo[0] <= dom.hi[0])) return true;  // (their triangles are all dead already)
  }
  double vol = 1, ext[3], emax = 0;
  for (int k = 0; k < 3; ++k) {
    ext[k] = dom.hi[k] - dom.lo[k];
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
    g.lo[k] = dom.lo[k];
    g.hi[k] = dom.hi[k];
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
  // kill cells [c0, c1] (consecutive ids) for a node, a word at a time
  auto set_range = [&](int node, int64_t c0, int64_t c1) {
    for (int64_t w = c0 >> 6; c0 <= c1; ++w) {
      const int64_t end = std::min(c1, w * 64 + 63);
      const int a = static_cast<int>(c0 & 63), b = static_cast<int>(end & 63);
      const uint64_t bits = (b == 63 ? ~uint64_t(0) : (uint64_t(1) << (b + 1)) - 1) & (~uint64_t(0) << a);
      kill[node * nwords + w].fetch_or(bits, std::memory_order_relaxed);
      c0 = end + 1;
    }
  };
  // label the cells of each killer's range and set the killed ones
  parallel_for(static_cast<int64_t>(killers.size()), threads, [&](int64_t ki) {
    const Killer& K = killers[ki];
    const int32_t Q = K.prim;
    Range r;
    if (!box_range(g, soup.prim_box[Q], r)) {  // Q's box misses the grid: all of it outside Q
      if (fill_outside[ki]) set_range(K.node, 0, g.cells() - 1);
      return;
    }
    // Whether the cells just beyond the range's ends along each axis miss Q's box (a component
    // reaching them is outside Q): not where Q's box reaches past the grid's domain.
    bool open_lo[3], open_hi[3];
    for (int k = 0; k < 3; ++k) {
      open_lo[k] = r.lo[k] > 0 || soup.prim_box[Q].lo[k] >= g.lo[k];
      open_hi[k] = r.hi[k] < g.n[k] - 1 || soup.prim_box[Q].hi[k] <= g.hi[k];
    }
    if (fill_outside[ki]) {  // (per row of cells along x: the parts outside the range)
      for (int32_t k = 0; k < g.n[2]; ++k)
        for (int32_t j = 0; j < g.n[1]; ++j) {
          const int64_t row = g.id(0, j, k), last = row + g.n[0] - 1;
          if (j < r.lo[1] || j > r.hi[1] || k < r.lo[2] || k > r.hi[2]) {
            set_range(K.node, row, last);
            continue;
          }
          if (r.lo[0] > 0) set_range(K.node, row, row + r.lo[0] - 1);
          if (r.hi[0] < g.n[0] - 1) set_range(K.node, row + r.hi[0] + 1, last);
        }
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
    // The components of the cells no triangle of Q meets, by runs of consecutive free cells
    // along x (a few per row, where a cell-by-cell flood fill visited every cell of the
    // range): runs of neighbouring rows (y or z) sharing an x are joined. A component
    // reaching past the range's ends into cells missing Q's box is outside Q; another is
    // labelled by a ray from its first cell in scan order.
    struct Run {
      int32_t x0, x1, row;  // row = z * L1 + y
    };
    std::vector<Run> runs;
    std::vector<int32_t> row_begin(static_cast<size_t>(L1) * L2 + 1, 0);
    for (int32_t row = 0; row < L1 * L2; ++row) {
      const uint8_t* l = lab.data() + static_cast<int64_t>(row) * L0;
      for (int32_t x = 0; x < L0;) {
        if (l[x] != kFree) {
          ++x;
          continue;
        }
        int32_t e = x;
        while (e + 1 < L0 && l[e + 1] == kFree) ++e;
        runs.push_back({x, e, row});
        x = e + 1;
      }
      row_begin[row + 1] = static_cast<int32_t>(runs.size());
    }
    std::vector<int32_t> parent(runs.size());
    for (size_t i = 0; i < runs.size(); ++i) parent[i] = static_cast<int32_t>(i);
    auto find = [&](int32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    // (joined to the smaller run index: a component's root is its first run in scan order)
    auto join_rows = [&](int32_t ra, int32_t rb) {  // runs of row ra with those of row rb
      int32_t i = row_begin[ra], j = row_begin[rb];
      while (i < row_begin[ra + 1] && j < row_begin[rb + 1]) {
        if (runs[i].x1 >= runs[j].x0 && runs[j].x1 >= runs[i].x0) {
          const int32_t u = find(i), v = find(j);
          if (u < v) parent[v] = u;
          else if (v < u) parent[u] = v;
        }
        if (runs[i].x1 < runs[j].x1) ++i;
        else ++j;
      }
    };
    for (int32_t z = 0; z < L2; ++z)
      for (int32_t y = 0; y < L1; ++y) {
        const int32_t row = z * L1 + y;
        if (y > 0) join_rows(row, row - 1);
        if (z > 0) join_rows(row, row - L1);
      }
    std::vector<uint8_t> out(runs.size(), 0);  // per root: reaches past the range (outside Q)
    for (size_t i = 0; i < runs.size(); ++i) {
      const Run& u = runs[i];
      const int32_t y = u.row % L1, z = u.row / L1;
      const bool beyond = (u.x0 == 0 && open_lo[0]) || (u.x1 == L0 - 1 && open_hi[0]) ||
                          (y == 0 && open_lo[1]) || (y == L1 - 1 && open_hi[1]) ||
                          (z == 0 && open_lo[2]) || (z == L2 - 1 && open_hi[2]);
      if (beyond) out[find(static_cast<int32_t>(i))] = 1;
    }
    std::vector<uint8_t> label(runs.size(), kFree);  // per root
    for (size_t i = 0; i < runs.size(); ++i) {
      const int32_t root = find(static_cast<int32_t>(i));
      if (label[root] == kFree) {
        label[root] = kOut;
        if (!out[root]) {
          const Run& u = runs[root];
          const int32_t ii = r.lo[0] + u.x0, j = r.lo[1] + u.row % L1, k = r.lo[2] + u.row / L1;
          double o[3] = {0.5 * (g.bound(0, ii) + g.bound(0, ii + 1)),
                         0.5 * (g.bound(1, j) + g.bound(1, j + 1)),
                         0.5 * (g.bound(2, k) + g.bound(2, k + 1))};
          rays.fetch_add(1, std::memory_order_relaxed);
          label[root] = ray_enclosed(soup, bvhs[Q], o, reach, slack) ? kIn : kOut;
        }
      }
      if (label[root] != K.label) continue;
      const Run& u = runs[i];
      const int64_t c0 = g.id(r.lo[0] + u.x0, r.lo[1] + u.row % L1, r.lo[2] + u.row / L1);
      set_range(K.node, c0, c0 + (u.x1 - u.x0));
    }
  });
  stats.rays = rays.load();

  // A live triangle whose every cell is killed for its primitive is dead. With live boxes
  // (KillGrid::live_) the others get the hull of their cells that are not killed: every point
  // of t outside it lies only in killed cells, so P is irrelevant around it.
  std::vector<Box>* live = kills && !kills->live_.empty() ? &kills->live_ : nullptr;
  std::vector<int64_t> made(np, 0);
  parallel_for(np, threads, [&](int64_t pp) {
    const int32_t P = static_cast<int32_t>(pp);
    const uint32_t mask = applies[P];
    if (!mask) return;
    for (int32_t t = soup.prim_tbegin[P]; t < soup.prim_tbegin[P + 1]; ++t) {
      if (dead[t]) continue;
      bool all = true, killed_first = false;
      Box hull = Box::empty();
      // (the hull costs a scan of all of t's cells: only where it can be much smaller than
      // t's box -- t spans many cells, or its first cell is killed)
      Range tr;
      const bool wide = box_range(g, soup.tri_box[t], tr) && tr.cells() > kLiveHullCells;
      int64_t seen = triangle_cells(g, soup, t, [&](int32_t i, int32_t j, int32_t k) {
        int64_t c = g.id(i, j, k);
        bool killed = false;
        for (uint32_t m = mask; m && !killed; m &= m - 1) {
          int node = __builtin_ctz(m);
          killed = (kill[node * nwords + (c >> 6)].load(std::memory_order_relaxed) >> (c & 63)) & 1;
        }
        if (killed && all) killed_first = true;
        if (!killed) {
          all = false;
          if (!live || !(wide || killed_first)) return true;  // one live cell keeps t
          const int32_t x[3] = {i, j, k};
          Box cb;
          for (int a = 0; a < 3; ++a) {
            cb.lo[a] = g.bound(a, x[a]);
            cb.hi[a] = g.bound(a, x[a] + 1);
          }
          hull.add(cb);
        }
        return false;
      });
      // (seen == 0: t misses the grid's domain, so it lies outside P's relevance box)
      if (all && (seen > 0 || rel)) {
        dead[t] = 1;
        ++made[P];
        if (live) (*live)[t] = Box::empty();
      } else if (live && (wide || killed_first)) {
        (*live)[t] = box_meet((*live)[t], hull);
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
  // (outside the grid's domain P is irrelevant: the domain holds P's relevance box within
  // P's box, where the segment lies)
  if (!box_range(g_, b, r)) return true;
  if (r.cells() > kSegmentBoxCells && depth < kMaxSegmentSplits) {
    Box m = mid_box(a, c), b1 = a, b2 = m;
    b1.add(m);
    b2.add(c);
    return box_killed(soup, mask, b1, f, g, depth + 1, a, m) &&
           box_killed(soup, mask, b2, f, g, depth + 1, m, c);
  }
  if (r.cells() > 64 * kSegmentBoxCells) return false;  // (degenerate boxes: not worth it)
  const PlaneFilter pf(g_, soup, f), pg(g_, soup, g);
  for (int32_t kk = r.lo[2]; kk <= r.hi[2]; ++kk) {
    const double cz = cell_centre(g_, 2, kk);
    for (int32_t jj = r.lo[1]; jj <= r.hi[1]; ++jj) {
      const double cy = cell_centre(g_, 1, jj);
      int32_t i0 = r.lo[0], i1 = r.hi[0];
      pf.row(g_, cy - pf.a[1], cz - pf.a[2], i0, i1);
      pg.row(g_, cy - pg.a[1], cz - pg.a[2], i0, i1);
      for (int32_t ii = i0; ii <= i1; ++ii) {
        const double cx = cell_centre(g_, 0, ii);
        if (!pf.may_meet(cx - pf.a[0], cy - pf.a[1], cz - pf.a[2]) ||
            !pg.may_meet(cx - pg.a[0], cy - pg.a[1], cz - pg.a[2]))
          continue;
        if (!killed_cell(mask, g_.id(ii, jj, kk))) return false;
      }
    }
  }
  // (no cell: the segment misses the grid's domain, as above)
  return true;
}

bool KillGrid::segment_killed(const Soup& soup, int32_t P, const Box& a, const Box& b, int32_t f,
                              int32_t g) const {
  Box s = a;
  s.add(b);
  if (!rel_.empty() && strictly_outside(s, rel_[P])) return true;
  if (nwords_ == 0 || !applies_[P]) return false;
  double m[3];
  for (int k = 0; k < 3; ++k) m[k] = 0.25 * ((a.lo[k] + a.hi[k]) + (b.lo[k] + b.hi[k]));
  if (!maybe_killed(P, m)) return false;
  // An end box wider than the split aims for (a point of nearly parallel planes, whose
  // certified box is wide): the halves holding it never get under kSegmentBoxCells, so the
  // split goes kMaxSegmentSplits deep and scans hundreds of cells per box (OpenSCAD's
  // example024, a rotated Menger sponge: 3.3 M boxes and 2 G cells for 37 K segments, 6/7 of
  // the run). Such a segment is not killed (conservative: it is inserted, and its pieces
  // are found pseudo later where they are).
  for (const Box* e : {&a, &b}) {
    Range r;
    if (box_range(g_, *e, r) && r.cells() > kSegmentBoxCells) return false;
  }
  return box_killed(soup, applies_[P], s, f, g, 0, a, b);
}

bool KillGrid::maybe_killed(int32_t P, const double p[3]) const {
  if (!rel_.empty()) {
    const Box& r = rel_[P];
    for (int k = 0; k < 3; ++k)
      if (!(p[k] >= r.lo[k] && p[k] <= r.hi[k])) return true;  // (outside the relevance box)
  }
  if (nwords_ == 0 || !applies_[P]) return false;
  int32_t c[3];
  for (int k = 0; k < 3; ++k) {
    if (!(p[k] >= g_.lo[k] && p[k] <= g_.hi[k])) return true;  // (outside the domain)
    c[k] = static_cast<int32_t>(std::clamp(std::floor((p[k] - g_.lo[k]) / g_.h[k]), 0.0, double(g_.n[k] - 1)));
  }
  return killed_cell(applies_[P], g_.id(c[0], c[1], c[2]));
}

bool KillGrid::plane_box_killed(const Soup& soup, int32_t P, const Box& b, int32_t f,
                                int32_t g) const {
  if (!rel_.empty() && strictly_outside(b, rel_[P])) return true;
  if (nwords_ == 0 || !applies_[P]) return false;
  return box_killed(soup, applies_[P], b, f, g, kMaxSegmentSplits, b, b);  // (no split)
}

void KillGrid::init_live(const Soup& soup, const std::vector<uint8_t>& dead) {
  live_.assign(soup.n_tris(), Box::empty());
  mag_ = 0;
  for (int32_t p = 0; p < soup.n_prims; ++p) {
    for (int k = 0; k < 3; ++k)
      mag_ = std::max({mag_, std::fabs(soup.prim_box[p].lo[k]), std::fabs(soup.prim_box[p].hi[k])});
    for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t)
      if (!dead[t]) live_[t] = rel_.empty() ? soup.tri_box[t] : box_meet(soup.tri_box[t], rel_[p]);
  }
}

void KillGrid::finish_live(const std::vector<uint8_t>& dead) {
  for (size_t t = 0; t < live_.size(); ++t)
    if (dead[t]) live_[t] = Box::empty();
}

namespace {
// Whether the plane of triangle y may meet box b: false only if b's centre is farther from
// the plane than b's half-extent along the normal by more than the rounding error of that
// test (a degree-3 polynomial in coordinates bounded by mag).
bool plane_may_meet(const Soup& soup, int32_t y, const Box& b, double mag) {
  const int32_t* v = soup.tv(y);
  const double *p = soup.vp(v[0]), *q = soup.vp(v[1]), *r = soup.vp(v[2]);
  double e1[3], e2[3], n[3], c[3], h[3];
  for (int k = 0; k < 3; ++k) {
    e1[k] = q[k] - p[k];
    e2[k] = r[k] - p[k];
    c[k] = 0.5 * b.lo[k] + 0.5 * b.hi[k] - p[k];
    h[k] = (0.5 * b.hi[k] - 0.5 * b.lo[k]) * (1.0 + 1e-9);
  }
  n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  const double tol = 4096.0 * std::numeric_limits<double>::epsilon() * mag * mag * mag;
  const double reach = h[0] * std::fabs(n[0]) + h[1] * std::fabs(n[1]) + h[2] * std::fabs(n[2]) + tol;
  return std::fabs(n[0] * c[0] + n[1] * c[1] + n[2] * c[2]) <= reach;
}
}  // namespace

bool KillGrid::pair_needed(const Soup& soup, int32_t x, int32_t y) const {
  const Box lx = box_meet(live_[x], soup.tri_box[y]);
  if (lx.lo[0] <= lx.hi[0] && plane_may_meet(soup, y, lx, mag_)) return true;
  const Box ly = box_meet(live_[y], soup.tri_box[x]);
  return ly.lo[0] <= ly.hi[0] && plane_may_meet(soup, x, ly, mag_);
}

}  // namespace ncsg
