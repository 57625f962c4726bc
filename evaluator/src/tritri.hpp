// Exact triangle-triangle intersection on input points (orient3d / orient2d only).
//
// The method is Moeller's interval-overlap framework (Sheng §5.1) made exact: the two
// intersection intervals lie on the line L of the two supporting planes, and their endpoints
// are compared along L with one orient3d on input points. For an endpoint x on edge ab of
// T1 (crossing plane 2) and an endpoint y on edge cd of T2 (crossing plane 1), with
// D = n1 x n2,
//     sign(D . (y - x)) = orient3d(a, b, c, d) * sign(n1 . (d - c)) * sign(n2 . (b - a)),
// because det[b-a, c-a, d-a] = (y-x) . ((d-c) x (b-a)) and, by Binet-Cauchy,
// (n1 x n2) . ((d-c) x (b-a)) = (n1.(d-c)) (n2.(b-a)). The two sign factors are known from
// the vertex-versus-plane signs. No point is ever constructed.
#pragma once

#include <cstdint>

#include "mesh.hpp"

namespace ncsg {

// Closed-set tests (touching counts), used by validation.
bool tri_tri_intersect_closed(const double* a0, const double* a1, const double* a2,
                              const double* b0, const double* b1, const double* b2);
bool seg_tri_intersect_closed(const double* p, const double* q, const double* t0,
                              const double* t1, const double* t2);
// Two triangles (u, v, w1) and (v, u, w2) sharing the edge uv fold onto each other.
bool shared_edge_fold(const double* u, const double* v, const double* w1, const double* w2);
// The same tests for triangles known to be coplanar (projection along axis k).
bool tri_tri_intersect_coplanar(int k, const double* a0, const double* a1, const double* a2,
                                const double* b0, const double* b1, const double* b2);
bool seg_tri_intersect_coplanar(int k, const double* p, const double* q, const double* t0,
                                const double* t1, const double* t2);
bool shared_edge_fold_coplanar(int k, const double* u, const double* v, const double* w1,
                               const double* w2);

enum class TTKind : uint8_t {
  None,        // disjoint (closed sets)
  Segment,     // a proper segment in general position: endpoints strictly inside edges
  Point,       // not coplanar, the closed triangles meet in exactly one point (no segment)
  EdgeTouch,   // not coplanar, an edge of one lies in the other's plane, and the surfaces
               // only touch there (all faces around that edge on one side): no segment
  Coplanar,    // coplanar and in contact
  Degenerate,  // in contact in a non-generic way (through a vertex, along an edge, touching)
};

// An endpoint of the intersection segment: the crossing of the edge (u, v) (global vertex
// ids, u < v) of one triangle with the supporting plane of the other one.
struct TTEnd {
  int32_t u, v;
  bool edge_of_first;  // the edge belongs to the first triangle (else to the second)
};

struct TTResult {
  TTKind kind = TTKind::None;
  TTEnd end[2];
  const char* why = "";
};

// Intersection of triangles t1 and t2 of the soup (of different primitives).
TTResult tri_tri_csg(const Soup& soup, int32_t t1, int32_t t2);

// ---- the general path (general.cpp): no configuration is excluded.
// A point: kind 0 the input vertex a; kind 1 the crossing of edge (a < b) with the plane of
// triangle c; kind 2 the crossing of edge (a < b) with the extra plane through the edge
// (c < d) and the point c + delta e_k (k a coordinate axis not parallel to the edge's face):
// the crossing of two coplanar edges.
struct GEnd {
  uint8_t kind;
  int32_t a, b, c, d, k;  // (unused fields 0: equal constructions compare equal)
  bool operator==(const GEnd& o) const {
    return kind == o.kind && a == o.a && b == o.b && c == o.c && d == o.d && k == o.k;
  }
};
// The plane cutting a segment out of its face: triangle tri's plane (tri >= 0), or the extra
// plane through edge (c < d) with axis k.
struct GCut {
  int32_t tri, c, d, k;
};
struct GSeg {
  int32_t face;  // the segment lies on this triangle (closed)
  GEnd p, q;     // distinct points
  GCut cut;
};
// The pieces of positive length of the intersection of the closed triangles t1, t2 (of
// different primitives), on each of them. Not coplanar: the common segment, on both faces.
// Coplanar: the parts of each one's edges inside the other (closed). Returns the count.
// inner (optional, per triangle): bit j set where edge j of the triangle is not to be clipped
// (general.cpp: it lies inside a flat patch, where its pieces would be dropped); *skipped
// (optional) counts those edges of a coplanar pair in contact. *coplanar (optional): whether
// the triangles are coplanar and meet (closed), whatever pieces are made. *meet (optional):
// false only when the closed triangles are certainly disjoint (true for a contact in a point,
// which makes no piece). *on_plane (optional): bit i set where corner i of t1 lies on t2's
// plane, bit 3 + i where corner i of t2 lies on t1's (0 where a plane separates them).
int tri_tri_general(const Soup& soup, int32_t t1, int32_t t2, GSeg out[8],
                    const uint8_t* inner = nullptr, bool* coplanar = nullptr,
                    int* skipped = nullptr, bool* meet = nullptr, uint8_t* on_plane = nullptr);

// About the middle of piece x, in doubles (an end on edge a-b is about where the edge's line
// meets triangle c's plane): for quick "no"s, never a decision.
void approx_middle(const Soup& soup, const GSeg& x, double m[3]);
// A certified box of end e: an input vertex, or the crossing of edge a-b with triangle c's
// plane (interval arithmetic; where its W's sign is not certain, the edge's box: the point lies
// on the edge); for kind 2 the edge's box.
Box certified_end_box(const Soup& soup, const GEnd& e);
// certified_end_box of the last few implicit ends asked (a pair's pieces on its two faces
// have the same ends: a pass over the pieces in pair order asks each twice in a row)
class RecentEndBoxes {
 public:
  Box get(const Soup& soup, const GEnd& e) {
    if (e.kind == 0) return certified_end_box(soup, e);
    for (int i = 0; i < kSize; ++i)
      if (end_[i] == e) return box_[i];
    const int i = next_++ % kSize;
    end_[i] = e;
    return box_[i] = certified_end_box(soup, e);
  }

 private:
  static constexpr int kSize = 4;
  GEnd end_[kSize] = {{255, 0, 0, 0, 0, 0}, {255, 0, 0, 0, 0, 0}, {255, 0, 0, 0, 0, 0}, {255, 0, 0, 0, 0, 0}};
  Box box_[kSize];
  int next_ = 0;
};

}  // namespace ncsg
