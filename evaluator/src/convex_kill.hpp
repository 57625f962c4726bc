// Convex primitives that fix the CSG tree: exact tests for pseudo-intersections the grid misses.
//
// Where a primitive R's membership fixes a node of the tree over every leaf of P
// (CsgTree::fixed_nodes: inside an operand of a union, outside an operand of an intersection),
// the membership does not depend on P anywhere R has that membership. A piece on a face of P
// lying there strictly (with a neighbourhood) is a pseudo-intersection (Sheng §6.2.1): the
// decisions on its two sides are equal, as for a piece in cells the grid kills (cell_trim.hpp),
// and the general path drops it the same way. The grid decides per cell and misses such pieces
// where R's surface passes within a fraction of a cell (rotated copies of one box, their sides
// crossing at small angles all along a face); for a convex R the test is exact for any box.
//
// R qualifies when it is clean (no self-intersection), not inside out, convex (every vertex on
// or behind every face's plane, exact orient3d) and small enough that a box test stays cheap
// (kMaxTriangles). The open piece between two ends lies strictly inside R when, for every face,
// both ends lie on or behind its plane and one strictly behind; strictly outside when, for
// some face, both lie on or in front and one strictly in front. An end on an edge of the
// input lies on a side where both of the edge's vertices do (exact orient3d on input points:
// the ends of a piece on a face flush with R's face, CAD's rule, are told exactly), else where
// its certified box's nearest corner does (exact orient3d on the corner's doubles; the corner
// from the normal's signs, exact orient2d). No tolerance decides anything.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "bvh.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"
#include "tritri.hpp"

namespace ncsg {

class ConvexKillers {
 public:
  // Primitives with more triangles are not tested (each box test visits every face).
  static constexpr int32_t kMaxTriangles = 128;

  // forced: per primitive q and membership b, the nodes that membership fixes
  // (forced[2 q + b] = tree.fixed_nodes(q, b == 1)). winding: per primitive, self-intersecting.
  ConvexKillers(const Soup& soup, const CsgTree& tree, const std::vector<std::vector<int32_t>>& forced,
                const std::vector<uint8_t>* winding, int threads);
  bool empty() const { return n_candidates_ == 0; }

  // A caller's pass over one block of pieces (in a fixed order: a block is the same pairs at
  // any thread count, so what it remembers does not make the result depend on the threads):
  // the primitives that decided last, most recent first (tried before a search), the last
  // ends' boxes, the last piece dropped, and how often asking and searching paid. After
  // kTrialAsks pieces with under one in kAskRate dropped, no more are asked; after
  // kTrialSearches searches with under one in kSearchRate finding one, no more searches.
  struct Block {
    static constexpr int kSize = 4;
    static constexpr int64_t kTrialAsks = 16, kAskRate = 32, kTrialSearches = 32, kSearchRate = 16;
    int32_t r[kSize] = {-1, -1, -1, -1};
    RecentEndBoxes ends;
    int64_t asks = 0, dropped = 0, searches = 0, found = 0;
    int32_t last_r = -1;  // the last piece dropped: its primitive, ends, box, inside or not
    GEnd last_p{}, last_q{};
    Box last_box;
    bool last_inside = false;
  };
  // Whether the open piece x on a face of P, cut by a triangle of primitive Q, lies strictly
  // inside or strictly outside a convex primitive R != P, Q whose membership there fixes a
  // node over every leaf of P; then `box` is a certified box of the piece. `block`: updated.
  bool killed(int32_t P, int32_t Q, const GSeg& x, Box& box, Block& block) const;

 private:
  struct Face {
    const double *a, *b, *c;
    int8_t sign[3];  // of the outward normal's components
    double n[3], d;  // the plane n.x = d, approximately (a filter for "no", nothing else)
  };
  // bit 0: R's membership inside it fixes a node over every leaf of P; bit 1: outside does
  int kills(int32_t R, int32_t P) const;
  // R's faces if every edge of R is convex and R is one component, else none (made on first
  // use); R convex: every vertex on or behind every face (checked on first use, exactly)
  const std::vector<Face>& faces_of(int32_t R) const;
  void build_faces(int32_t R) const;
  bool convex(int32_t R) const;
  bool candidate(int32_t R) const { return box_[R].lo[0] <= box_[R].hi[0]; }
  // the point m lies, approximately, strictly behind every face of R (a quick "no" to both
  // tests: m is a piece's middle)
  bool roughly_inside(int32_t R, const double m[3]) const;
  // Where end e (certified box eb) lies w.r.t. face f's plane, certified: `dir` -1 asks
  // "behind", +1 "in front"; returns 2 strictly on that side, 1 on that side or on the plane,
  // 0 not known (an end on edge a-b lies on that side of the plane where a and b both do)
  int end_side(const Face& f, const GEnd& e, const Box& eb, int dir) const;
  // the open piece strictly inside R / strictly outside R
  bool inside(int32_t R, const GEnd& p, const Box& bp, const GEnd& q, const Box& bq) const;
  bool outside(int32_t R, const GEnd& p, const Box& bp, const GEnd& q, const Box& bq, const double mid[3]) const;

  const Soup& soup_;
  const CsgTree& tree_;
  const std::vector<std::vector<int32_t>>& forced_;

  mutable std::vector<std::vector<Face>> faces_;  // per candidate primitive: its faces (faces_of)
  mutable std::unique_ptr<std::once_flag[]> built_;
  mutable std::unique_ptr<std::atomic<uint8_t>[]> ready_;  // per primitive: faces_ is set
  mutable std::unique_ptr<std::once_flag[]> verified_;  // per primitive: convex_ is set
  mutable std::unique_ptr<std::atomic<int8_t>[]> convex_;  // per primitive: -1 not known yet, 0, 1
  mutable std::unique_ptr<std::atomic<int32_t>[]> last_beyond_;  // per primitive (roughly_inside)
  std::vector<Box> box_;  // per candidate primitive: its box grown by a rounding margin (a
                          // filter), else empty
  Bvh bvh_;               // over box_
  int32_t n_candidates_ = 0;
  bool any_outside_ = false;              // some primitive's being outside fixes a node
  std::vector<uint8_t> fixes_root_;       // per primitive, bit b: its membership b fixes the root
};

}  // namespace ncsg
