// CSG-tree trimming per grid cell (Sheng §6.1: common labels shared by a region, the CSG tree
// trimmed by them), finer than the per-triangle trimming of trim.hpp.
//
// A uniform grid is laid over the scene. For a primitive Q, a cell that no triangle of Q meets
// (a conservative triangle-cell filter: a cell Q's surface passes through is always marked)
// lies wholly on one side of Q's surface, and face-adjacent such cells lie on the same side: the
// untouched cells of Q's range fall into components, each labelled by one exact ray parity test
// (trim.hpp) or, when it reaches past Q's bounding box, as outside without one. If that label
// forces a node A of the CSG tree (CsgTree::forced_ancestor), the membership function does not
// depend on any primitive with all its leaves under A anywhere in the cell.
//
// A live triangle t of P all of whose cells are killed in that way, possibly by different
// primitives in different cells, is made dead: no part of it can be output (the membership
// does not depend on P at any point of t). The pipeline treats it exactly as the dead
// triangles of trim.hpp (pairs of two dead triangles are dropped, dead faces are neither
// tessellated nor flooded), so the result is unchanged, only cheaper; with many overlapping
// primitives (Ring with n spheres) most of the pseudo-intersections go this way.
//
// No epsilon decides anything: the triangle-cell test only filters, with a rigorous
// floating-point error bound on the side of "touches"; labels come from exact ray parity.
#pragma once

#include <cstdint>
#include <vector>

#include "bvh.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"
#include "relevance.hpp"

namespace ncsg {

struct CellTrimStats {
  int64_t cells = 0;          // grid cells
  int64_t dead_triangles = 0; // triangles made dead here (not already dead)
  int64_t rays = 0;           // component labels found by ray parity
  int64_t killer_nodes = 0;   // distinct forced CSG nodes used
};

// The uniform grid: cell i along axis k is the closed interval [bound(k, i), bound(k, i + 1)].
struct CellGrid {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, h[3] = {1, 1, 1};
  int32_t n[3] = {0, 0, 0};
  double mag = 0;  // the largest coordinate magnitude (error bounds)

  double bound(int k, int32_t i) const { return i >= n[k] ? hi[k] : lo[k] + i * h[k]; }
  int64_t cells() const { return int64_t(n[0]) * n[1] * n[2]; }
  int64_t id(int32_t i, int32_t j, int32_t k) const { return (int64_t(k) * n[1] + j) * n[0] + i; }
  // the cells [i0, i1] along axis k meeting [a, b] (exact comparisons with the bounds)
  bool range(int k, double a, double b, int32_t& i0, int32_t& i1) const;
};

// The killed cells, kept for the intersection phase (intersect.hpp): a segment on a live face
// of P whose every cell is killed for P lies where the membership does not depend on P, so
// the decisions on its two sides are equal -- a pseudo-intersection (Sheng §6.2.1) that need
// not be tessellated there. Also a segment strictly outside P's relevance box (relevance.hpp):
// the membership does not depend on P anywhere there. Empty when neither is known.
class KillGrid {
 public:
  bool empty() const { return nwords_ == 0 && rel_.empty(); }
  // Whether a segment on the planes of triangles f (of P) and g, with endpoints in the boxes a
  // and b, lies strictly outside P's relevance box or in cells all killed for P (conservative:
  // false when unsure).
  bool segment_killed(const Soup& soup, int32_t P, const Box& a, const Box& b, int32_t f,
                      int32_t g) const;
  // A quick "no" before segment_killed, right or not: false when the cell of p (about a
  // segment's midpoint) is not killed for P (most segments tested are not killed; the walk
  // over their cells would find that cell later).
  bool maybe_killed(int32_t P, const double p[3]) const;
  // Whether every point of the planes of triangles f (P's face) and g (f again: f's plane
  // only) in box b lies strictly outside P's relevance box or in cells killed for P
  // (conservative, as segment_killed).
  bool plane_box_killed(const Soup& soup, int32_t P, const Box& b, int32_t f, int32_t g) const;
  // the relevance boxes, per primitive (relevance.hpp)
  void set_relevance(std::vector<Box> rel) { rel_ = std::move(rel); }

  // Live boxes (per triangle t of P): a box outside which every point of t has a neighbourhood
  // where the membership does not depend on P (outside P's relevance box, or only in cells
  // killed for P); empty for a dead triangle. Before trimming: box(t) within P's relevance box
  // (init_live, on both trimming paths, trim.cpp); cell_trim narrows it to the hull of t's
  // cells that are not killed, where that can be much smaller (t spans many cells, or its
  // first cell is killed); then the dead ones are emptied (finish_live).
  void init_live(const Soup& soup, const std::vector<uint8_t>& dead);
  void finish_live(const std::vector<uint8_t>& dead);
  bool has_live() const { return !live_.empty(); }
  const Box& live(int32_t t) const { return live_[t]; }
  // Whether the pair (x, y) of triangles of different primitives must be tested: the plane of
  // one may meet the other's live box (within its own box). Otherwise their intersection, if
  // any, lies where neither primitive matters: a pseudo-intersection on both faces
  // (conservative filter with a rigorous rounding bound: true when unsure).
  bool pair_needed(const Soup& soup, int32_t x, int32_t y) const;

 private:
  friend bool cell_trim(const Soup&, const CsgTree&, const std::vector<Bvh>&, std::vector<uint8_t>&,
                        CellTrimStats&, int, KillGrid*, const std::vector<Box>*);
  bool killed_cell(uint32_t mask, int64_t c) const {
    for (uint32_t m = mask; m; m &= m - 1)
      if ((bits_[__builtin_ctz(m) * nwords_ + (c >> 6)] >> (c & 63)) & 1) return true;
    return false;
  }
  bool box_killed(const Soup& soup, uint32_t mask, const Box& b, int32_t f, int32_t g, int depth,
                  const Box& a, const Box& c) const;
  CellGrid g_;
  int64_t nwords_ = 0;
  std::vector<uint64_t> bits_;     // one bitset per forced node
  std::vector<uint32_t> applies_;  // per primitive: the nodes whose kills apply to it
  std::vector<Box> rel_;           // per primitive: its relevance box (or none)
  std::vector<Box> live_;          // per triangle: its live box (or none)
  double mag_ = 0;                 // the largest coordinate magnitude (pair_needed's bound)
};


// dead: per triangle, updated in place (live triangles may become dead, never the reverse).
// Returns false (and changes nothing) when no grid fits the scene (cells far below the
// coordinates' magnitude, or too many of them): trim.cpp then trims per triangle.
// kills (optional): the killed cells, kept (KillGrid). rel (optional): the primitives'
// relevance boxes (relevance.hpp); the grid then covers only the part of the scene where some
// primitive's triangles can matter (the rest is killed for every primitive the grid serves), so
// its cells are finer where the result can be (n-ary intersections, differences).
bool cell_trim(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
               std::vector<uint8_t>& dead, CellTrimStats& stats, int threads,
               KillGrid* kills = nullptr, const std::vector<Box>* rel = nullptr);

}  // namespace ncsg
