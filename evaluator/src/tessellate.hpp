// Tessellation of one face (Sheng §6.2.1), exact: a constrained triangulation of the face's
// triangle with given points (on its edges or inside) and constraint segments between them,
// computed in the face's plane projected along its dominant normal axis, with every decision
// an exact orient2d on the implicit points. Nothing is rounded here.
//
// Algorithm: incremental point insertion (walk to the containing triangle, split it in three,
// or split an edge in two), then constraint recovery by edge flips (Sloan 1993): the edges
// a constraint crosses are flipped, when they are diagonals of strictly convex
// quadrilaterals, until the constraint is an edge (this works on any triangulation). A vertex
// lying exactly on a constraint splits it. Constraints are expected not to cross each other
// (the caller inserts their crossing points first); a crossing is reported as an error, never
// silently resolved. The result is a valid (not necessarily Delaunay) constrained
// triangulation.
//
// The interface is independent of the method, so the triangulator can be replaced.
#pragma once

#include <array>
#include <climits>
#include <cstdint>
#include <vector>

#include "implicit_point.hpp"

namespace ncsg {

// Edge tags of sub-triangles
constexpr int32_t kTagPlain = -1;                     // interior, not on a constraint
// general path (general.cpp): a constraint along which exactly one other surface, of
// primitive q, crosses the face transversally has tag kGeneralSimpleTag + q for a clean q,
// kGeneralSimpleTag + n_prims + g for a self-intersecting one (g: the crossing triangle;
// labels carried across it, classify.cpp); any other constraint has tag 0
constexpr int32_t kGeneralSimpleTag = 1;
inline constexpr int32_t boundary_tag(int k) { return -2 - k; }  // on the face's edge k
inline constexpr bool is_boundary_tag(int32_t t) { return t <= -2; }
inline constexpr int boundary_edge_of(int32_t t) { return -2 - t; }

// Lines a point is known to lie on, by construction: the face's edge k (edge_line(k)) or the
// intersection of the face's plane with the plane of triangle g (g >= 0). Three points
// sharing a line are collinear, which the triangulator then knows without arithmetic (an
// exactly collinear triple is the one case the interval filter can never decide).
constexpr int32_t kNoLine = INT32_MIN;
inline constexpr int32_t edge_line(int k) { return -10 - k; }
using PointLines = std::array<int32_t, 4>;
inline void add_line(PointLines& l, int32_t id) {
  for (int32_t& x : l) {
    if (x == id) return;
    if (x == kNoLine) {
      x = id;
      return;
    }
  }  // more than 4 lines through a point: forget the extra ones (only costs speed)
}
inline PointLines no_lines() { return {kNoLine, kNoLine, kNoLine, kNoLine}; }

// Collinearity a caller knows by construction that the points' keys do not show (general.cpp:
// points on one plane other than the face's), asked only where the floating-point filters
// leave an orient2d open. collinear(face, p, q, r): true only if p, q and r, points of the
// plane of triangle `face`, are collinear.
class CollinearTest {
 public:
  virtual bool collinear(int32_t face, int32_t p, int32_t q, int32_t r) const = 0;

 protected:
  ~CollinearTest() = default;
};

struct TessInput {
  int axis = 2;            // projection axis (dominant normal component of the face)
  int32_t face = -1;       // the triangle whose plane holds the points (for `collinear`)
  const CollinearTest* collinear = nullptr;  // optional
  int32_t corner[3];       // the face's corners (point ids), in the face's orientation
  std::vector<int32_t> points;  // further points (ids), on the edges or inside; unique
  std::vector<PointLines> lines;  // optional, parallel to points
  struct Con {
    int32_t a, b;  // point ids (both among corners/points)
    int32_t tag;   // >= 0: a constraint (e.g. the primitive whose surface it follows)
  };
  std::vector<Con> cons;
  // Constraints may overlap each other (collinear pieces of several primitives: the edge keeps
  // the first tag) and run along the face's boundary (the boundary tag is kept).
  bool permissive = false;
};

// A sub-triangle, oriented like the face. Edge i is v[i] -> v[(i+1)%3]; nb[i] is the
// sub-triangle across it (index in the output vector) or -1 on the face boundary; tag[i] is
// kTagPlain, a constraint tag (>= 0), or boundary_tag(k).
struct SubTri {
  int32_t v[3];
  int32_t nb[3];
  int32_t tag[3];
};

// Throws InternalError on broken invariants and UnsupportedError when two distinct points
// coincide or two constraints overlap or cross.
void tessellate_face(const PointTable& pts, const TessInput& in, std::vector<SubTri>& out);

// The sub-triangles (indices into tris) whose closed region may meet the closed segment
// between points a and b, appended to out: those whose box meets the segment's (a superset;
// an exact 2D separation test per pair cost more than what it saved later).
void subtris_meeting_segment(const PointTable& pts, const std::vector<SubTri>& tris, int32_t a,
                             int32_t b, std::vector<int32_t>& out);

}  // namespace ncsg
