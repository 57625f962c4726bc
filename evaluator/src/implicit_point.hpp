// Implicit points: intersection points are never rounded while ncsg works with them. Each is
// defined symbolically by input elements and carries
//   * homogeneous coordinates (X, Y, Z, W), W > 0, as outward-rounded intervals (the filter),
//   * the same coordinates exactly (dyadic big integers), computed lazily on first need,
//   * a double approximation (used for boxes and for writing the output, nowhere else).
//
// Kinds:
//   Input  -- an input vertex (X, Y, Z, 1);
//   LPI    -- line-plane intersection: the edge (u, v) of one triangle (u < v, so the same
//             point is built identically by every face that meets it) with the supporting
//             plane of triangle t;  P = u + (v - u) * (n.(r - u)) / (n.(v - u));
//   TPI    -- three-plane intersection: the supporting planes of triangles t1 < t2 < t3
//             (two intersection segments crossing inside a face, Sheng Fig. 13);
//   Centroid -- of three points (a ray origin strictly inside a sub-triangle).
// Plane ids (LPI's c, TPI's a, b, c): a triangle id, or n_tris + i for the i-th extra plane
// of the table (PointTable::add_plane: three exact points, e.g. a plane through an edge of a
// coplanar triangle and a point off their common plane -- the crossing of two coplanar edges
// is the LPI of one edge with such a plane through the other).
// Point ids: [0, n_input) are the input vertices (global vertex ids), then implicit points.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include "arith.hpp"
#include "dd_ball.hpp"
#include "mesh.hpp"
#include "predicates.hpp"

namespace ncsg {

template <class T>
struct HP {
  T v[4];  // X, Y, Z, W
};

enum class PKind : uint8_t { Input = 0, LPI = 1, TPI = 2 };

struct PointKey {
  uint8_t kind;
  int32_t a, b, c;  // LPI: edge (a < b), triangle c.  TPI: triangles a < b < c.
  bool operator<(const PointKey& o) const {
    if (kind != o.kind) return kind < o.kind;
    if (a != o.a) return a < o.a;
    if (b != o.b) return b < o.b;
    return c < o.c;
  }
  bool operator==(const PointKey& o) const {
    return kind == o.kind && a == o.a && b == o.b && c == o.c;
  }
};

// ---------------------------------------------------------------- constructions

template <class T>
HP<T> hp_input(const double* p) {
  return HP<T>{{T(p[0]), T(p[1]), T(p[2]), T(1.0)}};
}

template <class T>
HP<T> hp_lpi(const double* p, const double* q, const double* r, const double* s, const double* t) {
  T rx(r[0]), ry(r[1]), rz(r[2]);
  T e1x = T(s[0]) - rx, e1y = T(s[1]) - ry, e1z = T(s[2]) - rz;
  T e2x = T(t[0]) - rx, e2y = T(t[1]) - ry, e2z = T(t[2]) - rz;
  T nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
  T px(p[0]), py(p[1]), pz(p[2]);
  T dx = T(q[0]) - px, dy = T(q[1]) - py, dz = T(q[2]) - pz;
  T w = nx * dx + ny * dy + nz * dz;
  T num = nx * (rx - px) + ny * (ry - py) + nz * (rz - pz);
  return HP<T>{{px * w + dx * num, py * w + dy * num, pz * w + dz * num, w}};
}

template <class T>
void plane_of(const double* a, const double* b, const double* c, T& nx, T& ny, T& nz, T& d) {
  T ax(a[0]), ay(a[1]), az(a[2]);
  T e1x = T(b[0]) - ax, e1y = T(b[1]) - ay, e1z = T(b[2]) - az;
  T e2x = T(c[0]) - ax, e2y = T(c[1]) - ay, e2z = T(c[2]) - az;
  nx = e1y * e2z - e1z * e2y;
  ny = e1z * e2x - e1x * e2z;
  nz = e1x * e2y - e1y * e2x;
  d = nx * ax + ny * ay + nz * az;
}

template <class T>
HP<T> hp_tpi(const double* const P1[3], const double* const P2[3], const double* const P3[3]) {
  T n1x, n1y, n1z, d1, n2x, n2y, n2z, d2, n3x, n3y, n3z, d3;
  plane_of(P1[0], P1[1], P1[2], n1x, n1y, n1z, d1);
  plane_of(P2[0], P2[1], P2[2], n2x, n2y, n2z, d2);
  plane_of(P3[0], P3[1], P3[2], n3x, n3y, n3z, d3);
  T w = det3(n1x, n1y, n1z, n2x, n2y, n2z, n3x, n3y, n3z);
  T x = det3(d1, n1y, n1z, d2, n2y, n2z, d3, n3y, n3z);
  T y = det3(n1x, d1, n1z, n2x, d2, n2z, n3x, d3, n3z);
  T z = det3(n1x, n1y, d1, n2x, n2y, d2, n3x, n3y, d3);
  return HP<T>{{x, y, z, w}};
}

template <class T>
HP<T> hp_centroid(const HP<T>& A, const HP<T>& B, const HP<T>& C) {
  T ab = A.v[3] * B.v[3], ac = A.v[3] * C.v[3], bc = B.v[3] * C.v[3];
  HP<T> r;
  for (int k = 0; k < 3; ++k) r.v[k] = A.v[k] * bc + B.v[k] * ac + C.v[k] * ab;
  r.v[3] = T(3.0) * ab * C.v[3];
  return r;
}

template <class T>
void hp_negate(HP<T>& p) {
  for (auto& c : p.v) c = -c;
}

// ---------------------------------------------------------------- predicate expressions

// orient3d(a, b, c, P) times W (> 0): the side of P w.r.t. the plane of triangle abc.
template <class T>
T plane_side_expr(const double* a, const double* b, const double* c, const HP<T>& P) {
  T nx, ny, nz, d;
  T ax(a[0]), ay(a[1]), az(a[2]);
  T e1x = T(b[0]) - ax, e1y = T(b[1]) - ay, e1z = T(b[2]) - az;
  T e2x = T(c[0]) - ax, e2y = T(c[1]) - ay, e2z = T(c[2]) - az;
  nx = e1y * e2z - e1z * e2y;
  ny = e1z * e2x - e1x * e2z;
  nz = e1x * e2y - e1y * e2x;
  const T& w = P.v[3];
  return nx * (P.v[0] - w * ax) + ny * (P.v[1] - w * ay) + nz * (P.v[2] - w * az);
}

// orient2d of three points projected along axis k (keeping (k+1)%3, (k+2)%3).
template <class T>
T orient2d_h_expr(int k, const HP<T>& P, const HP<T>& Q, const HP<T>& R) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  return det3(P.v[i], P.v[j], P.v[3], Q.v[i], Q.v[j], Q.v[3], R.v[i], R.v[j], R.v[3]);
}

// orient3d(P, q, a, b) times W^3.
template <class T>
T orient3d_h_expr(const HP<T>& P, const double* q, const double* a, const double* b) {
  const T& w = P.v[3];
  T r[3][3];
  const double* pts[3] = {q, a, b};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r[i][k] = w * T(pts[i][k]) - P.v[k];
  return det3(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2]);
}

// ---------------------------------------------------------------- the point table

class PointTable {
 public:
  explicit PointTable(const Soup* soup = nullptr);
  void reset(const Soup* soup);

  int32_t n_input() const { return n_input_; }
  int32_t size() const { return n_input_ + static_cast<int32_t>(keys_.size()); }
  bool is_input(int32_t id) const { return id < n_input_; }
  // An input point, or an implicit one whose exact coordinates are doubles by construction
  // (axis_point): xyz(id) are then its exact coordinates, and the predicates on it are those
  // of input points (double filters, then expansions), never GMP.
  bool is_explicit(int32_t id) const { return id < n_input_ || explicit_[id - n_input_]; }
  const double* xyz(int32_t id) const {
    return id < n_input_ ? soup_->vp(id) : approx_[id - n_input_].data();
  }
  const PointKey& key(int32_t id) const { return keys_[id - n_input_]; }

  // Append implicit points with these keys (sorted, unique); computes their filters and
  // approximations in parallel. Returns the id of the first one.
  int32_t append(const std::vector<PointKey>& keys, int threads);

  HP<Interval> ival(int32_t id) const {
    if (id < n_input_) return hp_input<Interval>(soup_->vp(id));
    return iv_[id - n_input_];
  }
  // The exact coordinates; for an input point `tmp` is filled and returned.
  const HP<Exact>& exact(int32_t id, HP<Exact>& tmp) const;
  // The coordinates as double-doubles with error radii (dd_ball.hpp), W > 0 certain, made on
  // first use and kept (from the input doubles, or where that is ill-conditioned from the
  // exact coordinates, rounded); for an explicit point `tmp` is filled and returned; nullptr
  // where they leave the double range.
  const HP<DdBall>* dd(int32_t id, HP<DdBall>& tmp) const;
  void approx(int32_t id, double out[3]) const;
  const Box& box(int32_t id) const { return box_[id - n_input_]; }  // implicit points only
  Box box_any(int32_t id) const;

  const Soup& soup() const { return *soup_; }

  // An extra plane through three points (copied; not collinear): its plane id.
  int32_t add_plane(const double* p, const double* q, const double* r);
  // The three points defining plane id `pl` (a triangle id or an extra plane).
  void plane_points(int32_t pl, const double* out[3]) const;

 private:
  std::vector<std::array<double, 9>> xplanes_;
  const Soup* soup_;
  int32_t n_input_ = 0;
  std::vector<PointKey> keys_;
  std::vector<HP<Interval>> iv_;
  std::vector<std::array<double, 3>> approx_;
  std::vector<Box> box_;
  std::vector<uint8_t> explicit_;
  mutable std::deque<std::atomic<HP<Exact>*>> ex_;
  mutable std::deque<std::atomic<const HP<DdBall>*>> dd_;
  void clear_cache();
  HP<Exact> compute_exact(const PointKey& k) const;
  void init_point(size_t i);
  bool axis_point(const PointKey& k, double out[3]) const;

 public:
  ~PointTable();
  PointTable(const PointTable&) = delete;
  PointTable& operator=(const PointTable&) = delete;
};

// Conservative box of X/W (W > 0 certain) from intervals; false if it cannot be formed.
bool quotient_box(const HP<Interval>& p, Box& b);
// Approximate X/W of an exact homogeneous point.
void exact_approx(const HP<Exact>& p, double out[3]);
// A box certain to hold a point whose exact_approx is a (within one ulp): a few ulps around a.
Box ulps_around(const double a[3]);

// ---------------------------------------------------------------- predicates on points

// Sign of point `id` w.r.t. the supporting plane of triangle t (orient3d(a, b, c, P)).
int side_of_plane(const PointTable& pts, int32_t t, int32_t id);
// orient2d of three points projected along axis k.
int orient2d_points(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
// The same from the floating-point filters only: kUncertain where they cannot decide.
int orient2d_points_filtered(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
// The filters after stage 0 (orient2d_ball_filter, below): for callers that ran it already.
int orient2d_points_past_ball(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
// The stage after the filters: 0 where two of the points are one (the same id) or
// on_one_edge_line (an exact zero is the case no filter decides, and the most expensive one
// in GMP), else double-double, else GMP.
int orient2d_points_exact(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
// p, q and r lie on the line of one input edge by construction (each is one of its ends or
// a crossing of it, an LPI point with that edge), so they are collinear in every projection.
bool on_one_edge_line(const PointTable& pts, int32_t p, int32_t q, int32_t r);
// Stage 0 of orient2d_points: a point's coordinates along axes (k + 1) % 3 and (k + 2) % 3
// (its projection along k) as centres of its certified box with radii, |exact - c| <=
// r (1 + 2^-53), r = 0 for explicit points; and the sign of orient2d on three such balls from
// plain doubles with a rigorous bound on the error (the radii propagated to first and second
// order, plus the rounding of every operation), or kUncertain. About a quarter of the cost of
// the outward-rounded intervals of stage 1, which decide what this bound leaves open.
struct Ball2 {
  double c[2], r[2];
};
Ball2 projected_ball(const PointTable& pts, int k, int32_t id);
// The same from a certified box of the point (box_any; a point's own box is exact for an
// explicit one, so its radii are 0 there too).
Ball2 box_ball(const Box& b, int k);
int orient2d_ball_filter(const Ball2& p, const Ball2& q, const Ball2& r);
// orient2d_points with stage 0's balls of p, q and r given (callers that project each point
// once and ask it many times).
int orient2d_points_from_balls(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r,
                               const Ball2& bp, const Ball2& bq, const Ball2& br);
// The double-double stage of the predicates above (dd_ball.hpp), between their filters and
// GMP: the sign, or kUncertain (exact zeros among them). (Not for same_point: the points it
// is asked about past their boxes are nearly always equal, which only GMP decides.)
int side_of_plane_dd(const PointTable& pts, int32_t t, int32_t id);
int orient2d_dd(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
int compare_dd(const PointTable& pts, int k, int32_t p, int32_t q);
// Exact equality of two points.
bool same_point(const PointTable& pts, int32_t p, int32_t q);
// Sign of coordinate k of p minus that of q.
int compare_coord(const PointTable& pts, int k, int32_t p, int32_t q);

// Exact evaluations of the predicates above: in GMP integers (their exact stage), and in
// floating-point expansions, kUncertain where the exponent range of the input coordinates
// involved leaves no room (implicit_point.cpp, "expansion stage": tested against GMP, not
// used by the predicates yet, being slower than the cached GMP coordinates).
int side_of_plane_expansion(const PointTable& pts, int32_t t, int32_t id);
int orient2d_expansion(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
int compare_expansion(const PointTable& pts, int k, int32_t p, int32_t q);
int side_of_plane_gmp(const PointTable& pts, int32_t t, int32_t id);
int orient2d_gmp(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r);
int compare_gmp(const PointTable& pts, int k, int32_t p, int32_t q);
bool same_point_gmp(const PointTable& pts, int32_t p, int32_t q);

// A free-standing implicit point (ray origins): its interval and exact coordinates.
struct LoosePoint {
  HP<Interval> iv;
  HP<Exact> ex;
  bool has_exact = false;
  // its coordinates in double-double (the stage between iv and ex): asked for once
  // (dd_tried), and there where its corners have them (has_dd)
  HP<DdBall> dd;
  bool dd_tried = false, has_dd = false;
  // its exact coordinates are the doubles xyz (the predicates on it are input-point ones)
  bool is_explicit = false;
  double xyz[3] = {0, 0, 0};
  // (the predicates' first stage: centre and radii of iv's quotient box, made on first use;
  // 0 not made, 1 made, 2 none: iv's W not certainly positive)
  int ball = 0;
  double centre[3], radius[3];
};
// Stage 0 of the predicates on a loose point: the sign of orient3d(a, b, c, x) for every x
// with |x_i - centre_i| <= radius_i (1 + 2^-53), from doubles with a rigorous bound on the
// error (the rounding of the determinant at the centre, bounded as orient3d's filter, plus the
// exact normal's reach over the radii), or kUncertain.
int orient3d_ball_filter(const double* a, const double* b, const double* c, const double* centre,
                         const double* radius);
// Makes a loose point's finer coordinates where a predicate needs them: its double-double
// ones (dd, has_dd) when `exact` is false, its exact ones (ex, has_exact) when true.
using MakeFiner = std::function<void(LoosePoint&, bool exact)>;
// The finer stages of a predicate on a loose point, after its intervals: double-double, then
// exact (expr_of evaluates the predicate's expression on either coordinates).
template <class Expr>
int loose_finer_sign(LoosePoint& P, const MakeFiner& make, Expr expr_of) {
  if (!P.dd_tried) {
    P.dd_tried = true;
    make(P, false);
  }
  if (P.has_dd) {
    const int r = sign_of(expr_of(P.dd));
    if (r != kUncertain) {
      predicate_counters().dd_decided.fetch_add(1, std::memory_order_relaxed);
      return r;
    }
  }
  if (!P.has_exact) make(P, true);
  return sign_of(expr_of(P.ex));
}
int side_of_plane_loose(const double* a, const double* b, const double* c, LoosePoint& P,
                        const MakeFiner& make);
int orient3d_loose(LoosePoint& P, const double* q, const double* a, const double* b,
                   const MakeFiner& make);

}  // namespace ncsg
