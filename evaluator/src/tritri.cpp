#include "tritri.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "implicit_point.hpp"
#include "predicates.hpp"

namespace ncsg {

namespace {

// ---------------------------------------------------------------- coplanar (2D) tests

bool on_segment_collinear(int k, const double* p, const double* a, const double* b) {
  // p is collinear with a, b (in the projection dropping k): is it within the segment?
  int i = (k + 1) % 3, j = (k + 2) % 3;
  return std::min(a[i], b[i]) <= p[i] && p[i] <= std::max(a[i], b[i]) &&
         std::min(a[j], b[j]) <= p[j] && p[j] <= std::max(a[j], b[j]);
}

bool segs_intersect_2d(int k, const double* p1, const double* p2, const double* q1,
                       const double* q2) {
  int d1 = orient2d_axis(k, q1, q2, p1), d2 = orient2d_axis(k, q1, q2, p2);
  int d3 = orient2d_axis(k, p1, p2, q1), d4 = orient2d_axis(k, p1, p2, q2);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && on_segment_collinear(k, p1, q1, q2)) return true;
  if (d2 == 0 && on_segment_collinear(k, p2, q1, q2)) return true;
  if (d3 == 0 && on_segment_collinear(k, q1, p1, p2)) return true;
  if (d4 == 0 && on_segment_collinear(k, q2, p1, p2)) return true;
  return false;
}

bool point_in_tri_2d(int k, const double* p, const double* a, const double* b, const double* c) {
  int s = orient2d_axis(k, a, b, c);
  if (s == 0) return false;  // degenerate projection (not used on such triangles)
  return orient2d_axis(k, a, b, p) * s >= 0 && orient2d_axis(k, b, c, p) * s >= 0 &&
         orient2d_axis(k, c, a, p) * s >= 0;
}

// (by edge pairs and containment: for triangles with a degenerate projection)
bool tri_tri_2d_edges(int k, const double* const A[3], const double* const B[3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (segs_intersect_2d(k, A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3])) return true;
  if (point_in_tri_2d(k, A[0], B[0], B[1], B[2])) return true;
  if (point_in_tri_2d(k, B[0], A[0], A[1], A[2])) return true;
  return false;
}

// Closed triangles A and B of one plane meet (in projection k): unless the line of an edge of
// one has the other strictly outside. Two disjoint convex polygons are strictly separated by a
// line parallel to an edge of one of them, and that edge's own line then separates them too;
// most coplanar pairs in contact-free boxes (cap fans) are decided by the first lines.
bool tri_tri_2d(int k, const double* const A[3], const double* const B[3]) {
  const int sa = orient2d_axis(k, A[0], A[1], A[2]), sb = orient2d_axis(k, B[0], B[1], B[2]);
  if (sa == 0 || sb == 0) return tri_tri_2d_edges(k, A, B);
  auto separated = [&](const double* const X[3], int s, const double* const Y[3]) {
    for (int i = 0; i < 3; ++i) {
      const double *p = X[i], *q = X[(i + 1) % 3];
      if (orient2d_axis(k, p, q, Y[0]) * s < 0 && orient2d_axis(k, p, q, Y[1]) * s < 0 &&
          orient2d_axis(k, p, q, Y[2]) * s < 0)
        return true;
    }
    return false;
  };
  return !separated(A, sa, B) && !separated(B, sb, A);
}

// ---------------------------------------------------------------- interval overlap on L

struct End {
  int a, b;    // local vertex indices: the point is edge a-b crossing the other plane
  int vertex;  // local index if the point is a vertex lying on the other plane, else -1
};
struct Iv {
  End lo, hi;
  bool point = false;     // the triangle only touches the plane at one vertex
  bool edge_in = false;   // an edge of the triangle lies in the other plane
};

// s: signs of the triangle's vertices w.r.t. the other plane (not all equal, not all 0).
void make_iv(const int s[3], bool first, Iv& iv) {
  for (int k = 0; k < 3; ++k) {
    int a = k, b = (k + 1) % 3, c = (k + 2) % 3;
    if (s[a] != 0 && s[b] * s[a] <= 0 && s[c] * s[a] <= 0) {
      End ei{a, b, s[b] == 0 ? b : -1};
      End ej{a, c, s[c] == 0 ? c : -1};
      bool pos = s[a] > 0;
      // Along D = n1 x n2, T1 with its lone vertex on the positive side of plane 2 runs
      // from the crossing on edge (a,c) to the one on edge (a,b); the other cases follow by
      // symmetry (negating a sign reverses the order, and D is reversed for T2).
      if (first == pos) {
        iv.lo = ej;
        iv.hi = ei;
      } else {
        iv.lo = ei;
        iv.hi = ej;
      }
      iv.point = false;
      iv.edge_in = s[b] == 0 && s[c] == 0;
      return;
    }
  }
  for (int k = 0; k < 3; ++k)
    if (s[k] == 0) {
      End e{(k + 1) % 3, k, k};
      iv.lo = iv.hi = e;
      iv.point = true;
      iv.edge_in = false;
      return;
    }
}

inline int sdiff(const int s[3], int a, int b) { return s[b] != 0 ? s[b] : -s[a]; }

enum Ov { kOvNone, kOvSegment, kOvTouch };
struct OvEnd {
  bool from_first;
  End e;
};

// sA: A's vertices against plane B; sB: B's vertices against plane A.
// *point (if given) is set when the contact is a single point: the closed triangles meet in
// exactly one point (the intervals on L touch at an end, or one triangle meets the other's
// plane at a lone vertex), so the pair contributes no segment to either surface.
Ov overlap(const double* const A[3], const double* const B[3], const int sA[3], const int sB[3],
           OvEnd out[2], const char** why, bool* point = nullptr) {
  Iv I1, I2;
  make_iv(sA, true, I1);
  make_iv(sB, false, I2);
  auto cmp = [&](const End& x, const End& y) {
    // sign of D . (y - x), x on A's edge, y on B's edge
    return orient3d(A[x.a], A[x.b], B[y.a], B[y.b]) * sdiff(sB, y.a, y.b) * sdiff(sA, x.a, x.b);
  };
  int c1 = cmp(I1.hi, I2.lo);
  if (c1 > 0) return kOvNone;
  int c2 = cmp(I1.lo, I2.hi);
  if (c2 < 0) return kOvNone;
  if (c1 == 0 || c2 == 0) {
    *why = "the triangles touch at a single point";
    if (point) *point = true;
    return kOvTouch;
  }
  if (I1.point || I2.point) {
    *why = "a vertex lies on the other surface";
    if (point) *point = true;
    return kOvTouch;
  }
  if (I1.edge_in || I2.edge_in) {
    *why = "the intersection runs along an edge";
    return kOvTouch;
  }
  int cs = cmp(I1.lo, I2.lo);
  if (cs == 0) {
    *why = "two edges meet (an intersection curve passes through an edge of both)";
    return kOvTouch;
  }
  out[0] = cs > 0 ? OvEnd{false, I2.lo} : OvEnd{true, I1.lo};
  int ce = cmp(I1.hi, I2.hi);
  if (ce == 0) {
    *why = "two edges meet (an intersection curve passes through an edge of both)";
    return kOvTouch;
  }
  out[1] = ce > 0 ? OvEnd{true, I1.hi} : OvEnd{false, I2.hi};
  if (out[0].e.vertex >= 0 || out[1].e.vertex >= 0) {
    *why = "an intersection curve passes through a vertex";
    return kOvTouch;
  }
  return kOvSegment;
}

void plane_signs(const double* const P[3], const double* const Q[3], int s[3]) {
  orient3d_three(P[0], P[1], P[2], Q, s);
}

bool all_same_strict(const int s[3]) {
  return (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0);
}

int zeros(const int s[3]) { return (s[0] == 0) + (s[1] == 0) + (s[2] == 0); }

// Triangle x (corners ix, X) has an edge in the plane of triangle y (corners Y) and y has no
// vertex on x's plane: the contact is (part of) that edge. The surfaces only touch there
// (no label changes on either side) iff every face around the edge in x's primitive has its
// third vertex strictly on the same side of y's plane: x's surface is then locally on one
// side of y's plane, and y's plane (y's surface near the contact, or, where the contact
// reaches y's boundary, a pair handled on its own) is on one side of it.
bool edge_fan_one_side(const Soup& soup, int32_t x, const int32_t* ix, const int sX[3],
                       const double* const Y[3]) {
  int k = -1;
  for (int i = 0; i < 3; ++i)
    if (sX[i] == 0 && sX[(i + 1) % 3] == 0) k = i;
  if (k < 0) return false;
  int s3 = sX[(k + 2) % 3];
  if (s3 == 0) return false;
  int32_t s0 = 3 * x + k;
  if (static_cast<size_t>(s0) >= soup.fan_next.size()) return false;
  int n = 0;
  for (int32_t e = soup.fan_next[s0]; e != s0; e = soup.fan_next[e]) {
    if (e < 0) return false;
    int32_t w = soup.T[3 * (e / 3) + (e % 3 + 2) % 3];
    if (orient3d(Y[0], Y[1], Y[2], soup.vp(w)) != s3) return false;
    if (++n > 1 << 20) return false;
  }
  return n > 0;
}

// Edge k1 of triangle t1 and edge k2 of triangle t2 (different primitives) lie on one line
// and overlap in a segment. The surfaces only touch along it iff, with the faces of both fans
// sorted radially about the line (exactly, as in mesh.cpp's pair_fan), no two directions
// coincide and each primitive's faces are consecutive: then each surface lies, near the
// line, inside one wedge of the other.
bool collinear_fans_touch(const Soup& soup, int32_t t1, int k1, int32_t t2, int k2) {
  const double* pu = soup.vp(soup.T[3 * t1 + k1]);
  const double* pv = soup.vp(soup.T[3 * t1 + (k1 + 1) % 3]);
  struct Item {
    int prim, half;
    const double* w;
  };
  std::vector<Item> it;
  for (int side = 0; side < 2; ++side) {
    int32_t s0 = side == 0 ? 3 * t1 + k1 : 3 * t2 + k2;
    if (static_cast<size_t>(s0) >= soup.fan_next.size()) return false;
    int32_t e = s0;
    int n = 0;
    do {
      if (e < 0 || ++n > 1 << 20) return false;
      it.push_back({side, 0, soup.vp(soup.T[3 * (e / 3) + (e % 3 + 2) % 3])});
      e = soup.fan_next[e];
    } while (e != s0);
  }
  const double* w0 = it[0].w;
  int k0 = dominant_axis(pu, pv, w0);
  int s0 = orient2d_axis(k0, pu, pv, w0);
  if (s0 == 0) return false;
  for (Item& x : it) {
    int o = orient3d(pu, pv, w0, x.w);
    if (o != 0) x.half = o > 0 ? 0 : 1;
    else {
      int q = orient2d_axis(k0, pu, pv, x.w) * s0;
      if (q == 0) return false;
      x.half = q > 0 ? 0 : 1;
    }
  }
  bool tie = false;
  std::sort(it.begin(), it.end(), [&](const Item& a, const Item& b) {
    if (a.half != b.half) return a.half < b.half;
    if (a.w == b.w) return a.prim < b.prim;
    int o = orient3d(pu, pv, a.w, b.w);
    if (o != 0) return o > 0;
    return a.prim < b.prim;
  });
  size_t m = it.size();
  int runs = 0;
  for (size_t i = 0; i < m; ++i) {
    const Item& a = it[i];
    const Item& b = it[(i + 1) % m];
    if (a.half == b.half && (a.w == b.w || orient3d(pu, pv, a.w, b.w) == 0)) tie = true;
    if (a.prim != b.prim) ++runs;
  }
  return !tie && runs == 2;
}

// The edge of triangle t (signs s of its corners against the other plane) lying in the other
// plane, or -1.
int edge_in_plane(const int s[3]) {
  for (int i = 0; i < 3; ++i)
    if (s[i] == 0 && s[(i + 1) % 3] == 0 && s[(i + 2) % 3] != 0) return i;
  return -1;
}

bool edge_touch_only(const Soup& soup, int32_t t1, int32_t t2, const int32_t* ia, const int32_t* ib,
                     const double* const A[3], const double* const B[3], const int sA[3],
                     const int sB[3]) {
  int za = zeros(sA), zb = zeros(sB);
  if (za == 2 && zb == 0) return edge_fan_one_side(soup, t1, ia, sA, B);
  if (zb == 2 && za == 0) return edge_fan_one_side(soup, t2, ib, sB, A);
  if (za == 2 && zb == 2) {
    // both edges on the line of the two planes, overlapping in a segment (point contacts
    // were decided before)
    int k1 = edge_in_plane(sA), k2 = edge_in_plane(sB);
    if (k1 < 0 || k2 < 0) return false;
    return collinear_fans_touch(soup, t1, k1, t2, k2);
  }
  return false;
}

// Coplanar triangles in contact: do their interiors overlap? (Separating axes: closed convex
// polygons with disjoint interiors are separated by the line of an edge of one of them.)
bool coplanar_interiors_overlap(int k, const double* const A[3], const double* const B[3]) {
  for (int side = 0; side < 2; ++side) {
    const double* const* P = side == 0 ? A : B;
    const double* const* Q = side == 0 ? B : A;
    int sp = orient2d_axis(k, P[0], P[1], P[2]);
    for (int i = 0; i < 3; ++i) {
      bool sep = true;
      for (int j = 0; j < 3 && sep; ++j)
        if (orient2d_axis(k, P[i], P[(i + 1) % 3], Q[j]) * sp > 0) sep = false;
      if (sep) return false;
    }
  }
  return true;
}

// Coplanar triangles touching without overlapping interiors: along a segment (an edge of each
// on one line, overlapping in more than a point; returns those edges) or at a point (false).
bool coplanar_contact_edges(int k, const double* const A[3], const double* const B[3], int& ka,
                            int& kb) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double *a0 = A[i], *a1 = A[(i + 1) % 3], *b0 = B[j], *b1 = B[(j + 1) % 3];
      if (orient2d_axis(k, a0, a1, b0) != 0 || orient2d_axis(k, a0, a1, b1) != 0) continue;
      // collinear: overlap in more than a point? compare along the dominant coordinate of the
      // line (exact comparisons of input coordinates)
      int i2 = (k + 1) % 3, j2 = (k + 2) % 3;
      int c = std::fabs(a1[i2] - a0[i2]) >= std::fabs(a1[j2] - a0[j2]) ? i2 : j2;
      if (a0[c] == a1[c]) c = c == i2 ? j2 : i2;
      double alo = std::min(a0[c], a1[c]), ahi = std::max(a0[c], a1[c]);
      double blo = std::min(b0[c], b1[c]), bhi = std::max(b0[c], b1[c]);
      if (std::max(alo, blo) < std::min(ahi, bhi)) {
        ka = i;
        kb = j;
        return true;
      }
    }
  return false;
}

}  // namespace

bool tri_tri_intersect_closed(const double* a0, const double* a1, const double* a2,
                              const double* b0, const double* b1, const double* b2) {
  const double* A[3] = {a0, a1, a2};
  const double* B[3] = {b0, b1, b2};
  int sA[3], sB[3];
  plane_signs(B, A, sA);
  if (all_same_strict(sA)) return false;
  plane_signs(A, B, sB);
  if (all_same_strict(sB)) return false;
  if (sB[0] == 0 && sB[1] == 0 && sB[2] == 0) return tri_tri_2d(dominant_axis(a0, a1, a2), A, B);
  OvEnd e[2];
  const char* why = "";
  return overlap(A, B, sA, sB, e, &why) != kOvNone;
}

bool seg_tri_intersect_closed(const double* p, const double* q, const double* t0,
                              const double* t1, const double* t2) {
  int sp = orient3d(t0, t1, t2, p), sq = orient3d(t0, t1, t2, q);
  if (sp * sq > 0) return false;
  if (sp == 0 && sq == 0) {
    int k = dominant_axis(t0, t1, t2);
    const double* T[3] = {t0, t1, t2};
    for (int i = 0; i < 3; ++i)
      if (segs_intersect_2d(k, p, q, T[i], T[(i + 1) % 3])) return true;
    return point_in_tri_2d(k, p, t0, t1, t2);
  }
  int a = orient3d(p, q, t0, t1), b = orient3d(p, q, t1, t2), c = orient3d(p, q, t2, t0);
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

bool shared_edge_fold(const double* u, const double* v, const double* w1, const double* w2) {
  if (orient3d(u, v, w1, w2) != 0) return false;
  int k = dominant_axis(u, v, w1);
  return orient2d_axis(k, u, v, w1) * orient2d_axis(k, u, v, w2) > 0;
}

bool tri_tri_intersect_coplanar(int k, const double* a0, const double* a1, const double* a2,
                                const double* b0, const double* b1, const double* b2) {
  const double* A[3] = {a0, a1, a2};
  const double* B[3] = {b0, b1, b2};
  return tri_tri_2d(k, A, B);
}

bool seg_tri_intersect_coplanar(int k, const double* p, const double* q, const double* t0,
                                const double* t1, const double* t2) {
  const double* T[3] = {t0, t1, t2};
  for (int i = 0; i < 3; ++i)
    if (segs_intersect_2d(k, p, q, T[i], T[(i + 1) % 3])) return true;
  return point_in_tri_2d(k, p, t0, t1, t2);
}

bool shared_edge_fold_coplanar(int k, const double* u, const double* v, const double* w1,
                               const double* w2) {
  return orient2d_axis(k, u, v, w1) * orient2d_axis(k, u, v, w2) > 0;
}

namespace {

// The corners of triangles t1, t2 and each one's corner signs against the other's plane;
// false if one lies strictly on one side of the other's plane (disjoint).
struct PairSetup {
  const int32_t *ia, *ib;
  const double *A[3], *B[3];
  int sA[3], sB[3];
  bool init(const Soup& soup, int32_t t1, int32_t t2) {
    ia = soup.tv(t1);
    ib = soup.tv(t2);
    for (int k = 0; k < 3; ++k) {
      A[k] = soup.vp(ia[k]);
      B[k] = soup.vp(ib[k]);
    }
    plane_signs(B, A, sA);
    if (all_same_strict(sA)) return false;
    plane_signs(A, B, sB);
    return !all_same_strict(sB);
  }
};

}  // namespace

TTResult tri_tri_csg(const Soup& soup, int32_t t1, int32_t t2) {
  TTResult r;
  PairSetup ps;
  if (!ps.init(soup, t1, t2)) return r;
  const int32_t *ia = ps.ia, *ib = ps.ib;
  const double* const* A = ps.A;
  const double* const* B = ps.B;
  const int* sA = ps.sA;
  const int* sB = ps.sB;
  if (sB[0] == 0 && sB[1] == 0 && sB[2] == 0) {
    int k = dominant_axis(A[0], A[1], A[2]);
    if (tri_tri_2d(k, A, B)) {
      if (!coplanar_interiors_overlap(k, A, B)) {
        int ka, kb;
        if (!coplanar_contact_edges(k, A, B, ka, kb)) {
          r.kind = TTKind::Point;
          r.why = "coplanar faces touching at a point";
          return r;
        }
        if (collinear_fans_touch(soup, t1, ka, t2, kb)) {
          r.kind = TTKind::EdgeTouch;
          r.why = "coplanar faces touching along an edge";
          return r;
        }
        r.kind = TTKind::Degenerate;
        r.why = "coplanar faces meeting along an edge, the surfaces crossing there";
        return r;
      }
      r.kind = TTKind::Coplanar;
      r.why = "coplanar overlapping faces";
    }
    return r;
  }
  OvEnd e[2];
  const char* why = "";
  bool point = false;
  Ov ov = overlap(A, B, sA, sB, e, &why, &point);
  if (ov == kOvNone) return r;
  if (ov == kOvTouch && point) {
    r.kind = TTKind::Point;
    r.why = why;
    return r;
  }
  if (ov == kOvTouch && edge_touch_only(soup, t1, t2, ia, ib, A, B, sA, sB)) {
    r.kind = TTKind::EdgeTouch;
    r.why = "the triangles touch along an edge";
    return r;
  }
  if (ov == kOvTouch) {
    r.kind = TTKind::Degenerate;
    r.why = why;
    return r;
  }
  r.kind = TTKind::Segment;
  for (int k = 0; k < 2; ++k) {
    const int32_t* idx = e[k].from_first ? ia : ib;
    int32_t u = idx[e[k].e.a], v = idx[e[k].e.b];
    r.end[k] = TTEnd{std::min(u, v), std::max(u, v), e[k].from_first};
  }
  return r;
}

namespace {

GEnd end_of(const int32_t* idx, const End& e, int32_t other) {
  if (e.vertex >= 0) return GEnd{0, idx[e.vertex], 0, 0, 0, 0};
  int32_t u = idx[e.a], v = idx[e.b];
  return GEnd{1, std::min(u, v), std::max(u, v), other, 0, 0};
}

// The dominant coordinate (of the two kept by projection k) of the segment p-q: exact
// comparisons of input coordinates along it order collinear points.
int line_coord(int k, const double* p, const double* q) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  int c = std::fabs(q[i] - p[i]) >= std::fabs(q[j] - p[j]) ? i : j;
  if (p[c] == q[c]) c = c == i ? j : i;
  return c;
}

// The part of edge (ip, iq) of triangle B (input vertex ids) inside the closed coplanar
// triangle A (vertex ids ia, projection axis k, B's extra-plane axis kb): false if it has no
// positive length.
bool clip_edge(const Soup& soup, int k, const int32_t* ia, int32_t ip, int32_t iq, int kb,
               GEnd& e0, GEnd& e1) {
  const double* A[3] = {soup.vp(ia[0]), soup.vp(ia[1]), soup.vp(ia[2])};
  const double *p = soup.vp(ip), *q = soup.vp(iq);
  int sa = orient2d_axis(k, A[0], A[1], A[2]);
  int op[3], oq[3];
  for (int i = 0; i < 3; ++i) {
    op[i] = orient2d_axis(k, A[i], A[(i + 1) % 3], p) * sa;
    oq[i] = orient2d_axis(k, A[i], A[(i + 1) % 3], q) * sa;
  }
  int c = line_coord(k, p, q);
  auto input = [](int32_t v) { return GEnd{0, v, 0, 0, 0, 0}; };
  for (int i = 0; i < 3; ++i)
    if (op[i] == 0 && oq[i] == 0) {  // along the line of A's edge i: overlap of the segments
      int32_t u = ia[i], w = ia[(i + 1) % 3];
      int32_t lo1 = soup.vp(ip)[c] <= soup.vp(iq)[c] ? ip : iq, hi1 = lo1 == ip ? iq : ip;
      int32_t lo2 = soup.vp(u)[c] <= soup.vp(w)[c] ? u : w, hi2 = lo2 == u ? w : u;
      int32_t lo = soup.vp(lo1)[c] >= soup.vp(lo2)[c] ? lo1 : lo2;
      int32_t hi = soup.vp(hi1)[c] <= soup.vp(hi2)[c] ? hi1 : hi2;
      if (!(soup.vp(lo)[c] < soup.vp(hi)[c])) return false;
      e0 = input(lo);
      e1 = input(hi);
      return true;
    }
  GEnd cand[6];
  int n = 0;
  if (op[0] >= 0 && op[1] >= 0 && op[2] >= 0) cand[n++] = input(ip);
  if (oq[0] >= 0 && oq[1] >= 0 && oq[2] >= 0) cand[n++] = input(iq);
  double lo = std::min(p[c], q[c]), hi = std::max(p[c], q[c]);
  int ol[3];
  for (int j = 0; j < 3; ++j) {
    ol[j] = orient2d_axis(k, p, q, A[j]);
    if (ol[j] == 0 && lo < A[j][c] && A[j][c] < hi) cand[n++] = input(ia[j]);
  }
  for (int i = 0; i < 3; ++i)
    if (op[i] * oq[i] < 0 && ol[i] * ol[(i + 1) % 3] < 0) {
      int32_t u = ia[i], w = ia[(i + 1) % 3];
      cand[n++] = GEnd{2, std::min(u, w), std::max(u, w), std::min(ip, iq), std::max(ip, iq), kb};
    }
  if (n < 2) return false;
  if (n > 2) throw InternalError("coplanar clipping: more than two boundary points");
  e0 = cand[0];
  e1 = cand[1];
  return true;
}

}  // namespace

int tri_tri_general(const Soup& soup, int32_t t1, int32_t t2, GSeg out[8], const uint8_t* inner,
                    bool* coplanar, int* skipped, bool* meet, uint8_t* on_plane) {
  if (coplanar) *coplanar = false;
  if (skipped) *skipped = 0;
  if (meet) *meet = false;
  if (on_plane) *on_plane = 0;
  PairSetup ps;
  if (!ps.init(soup, t1, t2)) return 0;  // (a plane strictly separates them)
  if (on_plane)
    for (int i = 0; i < 3; ++i) *on_plane |= (ps.sA[i] == 0) << i | (ps.sB[i] == 0) << (3 + i);
  const int32_t *ia = ps.ia, *ib = ps.ib;
  const double* const* A = ps.A;
  const double* const* B = ps.B;
  const int* sA = ps.sA;
  const int* sB = ps.sB;
  int n = 0;
  if (sB[0] == 0 && sB[1] == 0 && sB[2] == 0) {
    int k = dominant_axis(A[0], A[1], A[2]);
    if (!tri_tri_2d(k, A, B)) return 0;
    if (coplanar) *coplanar = true;
    if (meet) *meet = true;
    for (int side = 0; side < 2; ++side) {
      const int32_t* ix = side == 0 ? ia : ib;  // the face the pieces lie on
      const int32_t* iy = side == 0 ? ib : ia;  // the triangle whose edges are clipped
      int32_t face = side == 0 ? t1 : t2;
      const uint8_t skip = inner ? inner[side == 0 ? t2 : t1] : 0;
      int ky = dominant_axis(soup.vp(iy[0]), soup.vp(iy[1]), soup.vp(iy[2]));
      for (int j = 0; j < 3; ++j) {
        if (skip >> j & 1) {
          if (skipped) ++*skipped;
          continue;
        }
        int32_t u = iy[j], w = iy[(j + 1) % 3];
        GEnd e0, e1;
        if (!clip_edge(soup, k, ix, u, w, ky, e0, e1)) continue;
        out[n++] = GSeg{face, e0, e1, GCut{-1, std::min(u, w), std::max(u, w), ky}};
      }
    }
    return n;
  }
  Iv I1, I2;
  make_iv(sA, true, I1);
  make_iv(sB, false, I2);
  if (I1.point || I2.point) {
    if (meet) *meet = true;  // (perhaps touching in that point: not told apart)
    return 0;
  }
  auto cmp = [&](const End& x, const End& y) {
    return orient3d(A[x.a], A[x.b], B[y.a], B[y.b]) * sdiff(sB, y.a, y.b) * sdiff(sA, x.a, x.b);
  };
  // (the intervals of the two triangles on their planes' line: apart, one common end, or
  // overlapping)
  const int above = cmp(I1.hi, I2.lo);
  if (above > 0) return 0;
  if (above == 0) {
    if (meet) *meet = true;
    return 0;
  }
  const int below = cmp(I1.lo, I2.hi);
  if (below < 0) return 0;
  if (meet) *meet = true;
  if (below == 0) return 0;
  GEnd lo = cmp(I1.lo, I2.lo) > 0 ? end_of(ib, I2.lo, t1) : end_of(ia, I1.lo, t2);
  GEnd hi = cmp(I1.hi, I2.hi) > 0 ? end_of(ia, I1.hi, t2) : end_of(ib, I2.hi, t1);
  out[n++] = GSeg{t1, lo, hi, GCut{t2, 0, 0, 0}};
  out[n++] = GSeg{t2, lo, hi, GCut{t1, 0, 0, 0}};
  return n;
}

// About the middle of piece x, in doubles (an end on edge a-b is about where the edge's
// line meets triangle c's plane): where KillGrid::maybe_killed gives its quick "no".
void approx_middle(const Soup& soup, const GSeg& x, double m[3]) {
  m[0] = m[1] = m[2] = 0;
  for (const GEnd* e : {&x.p, &x.q}) {
    const double *a = soup.vp(e->a), *b = soup.vp(e->b);
    double t = 0;
    if (e->kind == 1) {
      const int32_t* c = soup.tv(e->c);
      const double *c0 = soup.vp(c[0]), *c1 = soup.vp(c[1]), *c2 = soup.vp(c[2]);
      const double u[3] = {c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]};
      const double v[3] = {c2[0] - c0[0], c2[1] - c0[1], c2[2] - c0[2]};
      const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      double da = 0, db = 0;
      for (int k = 0; k < 3; ++k) {
        da += n[k] * (a[k] - c0[k]);
        db += n[k] * (b[k] - c0[k]);
      }
      t = da != db ? da / (da - db) : 0.5;
    } else if (e->kind != 0) {
      t = 0.5;
    }
    for (int k = 0; k < 3; ++k) m[k] += 0.5 * (a[k] + t * (b[k] - a[k]));
  }
}

// A certified box of end e: an input vertex, or the crossing of edge a-b with triangle c's
// plane (interval arithmetic; where its W's sign is not certain, the edge's box: the point
// lies on the edge).
Box certified_end_box(const Soup& soup, const GEnd& e) {
  Box b;
  for (int k = 0; k < 3; ++k) b.lo[k] = b.hi[k] = soup.vp(e.a)[k];
  if (e.kind == 0) return b;
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = std::min(b.lo[k], soup.vp(e.b)[k]);
    b.hi[k] = std::max(b.hi[k], soup.vp(e.b)[k]);
  }
  if (e.kind != 1) return b;
  const int32_t* c = soup.tv(e.c);
  HP<Interval> iv = hp_lpi<Interval>(soup.vp(e.a), soup.vp(e.b), soup.vp(c[0]), soup.vp(c[1]),
                                     soup.vp(c[2]));
  const int sw = sign_of(iv.v[3]);
  if (sw == kUncertain || sw == 0) return b;
  if (sw < 0) hp_negate(iv);
  Box q;
  if (!quotient_box(iv, q)) return b;
  for (int k = 0; k < 3; ++k) {  // (both hold the point: their common part does)
    b.lo[k] = std::max(b.lo[k], q.lo[k]);
    b.hi[k] = std::min(b.hi[k], q.hi[k]);
  }
  return b;
}

}  // namespace ncsg
