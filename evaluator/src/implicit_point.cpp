#include "implicit_point.hpp"

#include <algorithm>
#include <cmath>

#include "expansion.hpp"
#include "parallel.hpp"

namespace ncsg {

PointTable::PointTable(const Soup* soup) : soup_(soup) {
  if (soup) n_input_ = soup->n_verts();
}

namespace {
// dd_'s mark of a point without double-double coordinates (W's sign not certain in them:
// outside the double range)
const HP<DdBall> kNoDd{};
}  // namespace

PointTable::~PointTable() { clear_cache(); }

void PointTable::clear_cache() {
  for (auto& a : ex_) delete a.load();
  ex_.clear();
  for (auto& a : dd_) {
    const HP<DdBall>* p = a.load();
    if (p != &kNoDd) delete p;
  }
  dd_.clear();
}

void PointTable::reset(const Soup* soup) {
  clear_cache();
  keys_.clear();
  iv_.clear();
  approx_.clear();
  box_.clear();
  explicit_.clear();
  xplanes_.clear();
  soup_ = soup;
  n_input_ = soup ? soup->n_verts() : 0;
}

int32_t PointTable::add_plane(const double* p, const double* q, const double* r) {
  xplanes_.push_back({p[0], p[1], p[2], q[0], q[1], q[2], r[0], r[1], r[2]});
  return soup_->n_tris() + static_cast<int32_t>(xplanes_.size()) - 1;
}

void PointTable::plane_points(int32_t pl, const double* out[3]) const {
  if (pl < soup_->n_tris()) {
    const int32_t* t = soup_->tv(pl);
    for (int k = 0; k < 3; ++k) out[k] = soup_->vp(t[k]);
    return;
  }
  const auto& x = xplanes_[pl - soup_->n_tris()];
  for (int k = 0; k < 3; ++k) out[k] = &x[3 * k];
}

template <class T>
static HP<T> raw_point(const PointTable& pt, const PointKey& k) {
  const Soup& s = pt.soup();
  if (k.kind == static_cast<uint8_t>(PKind::LPI)) {
    const double* t[3];
    pt.plane_points(k.c, t);
    return hp_lpi<T>(s.vp(k.a), s.vp(k.b), t[0], t[1], t[2]);
  }
  const double *P1[3], *P2[3], *P3[3];
  pt.plane_points(k.a, P1);
  pt.plane_points(k.b, P2);
  pt.plane_points(k.c, P3);
  return hp_tpi<T>(P1, P2, P3);
}

HP<Exact> PointTable::compute_exact(const PointKey& k) const {
  HP<Exact> r = raw_point<Exact>(*this, k);
  int sw = sign_of(r.v[3]);
  if (sw == 0) throw InternalError("implicit point at infinity");
  if (sw < 0) hp_negate(r);
  return r;
}

const HP<Exact>& PointTable::exact(int32_t id, HP<Exact>& tmp) const {
  if (is_explicit(id)) {
    tmp = hp_input<Exact>(xyz(id));
    return tmp;
  }
  auto& slot = ex_[id - n_input_];
  HP<Exact>* p = slot.load(std::memory_order_acquire);
  if (p) return *p;
  predicate_counters().implicit_exact.fetch_add(1, std::memory_order_relaxed);
  auto* fresh = new HP<Exact>(compute_exact(keys_[id - n_input_]));
  HP<Exact>* expected = nullptr;
  if (slot.compare_exchange_strong(expected, fresh, std::memory_order_acq_rel)) return *fresh;
  delete fresh;
  return *expected;
}

namespace {
// Whether double-double coordinates locate the point (approximately a) to within 2^-80 of its
// magnitude: else they came from differences of nearly equal terms (an edge nearly in the
// plane it crosses), and the nearly degenerate predicates the stage is for would not be decided.
bool well_conditioned(const HP<DdBall>& h, const double a[3]) {
  const double w = std::fabs(h.v[3].hi);
  if (!(h.v[3].err <= 0x1p-80 * w)) return false;  // (also NaN)
  const double mag = std::max(std::fabs(a[0]), std::max(std::fabs(a[1]), std::fabs(a[2])));
  for (int c = 0; c < 3; ++c)
    if (!(h.v[c].err <= 0x1p-80 * w * mag)) return false;
  return true;
}

// the implicit points' double-double stage skipped where it keeps failing (predicates.hpp)
thread_local DdGate implicit_dd_gate;
}  // namespace

const HP<DdBall>* PointTable::dd(int32_t id, HP<DdBall>& tmp) const {
  if (is_explicit(id)) {
    tmp = hp_input<DdBall>(xyz(id));
    return &tmp;
  }
  auto& slot = dd_[id - n_input_];
  const HP<DdBall>* p = slot.load(std::memory_order_acquire);
  if (!p) {
    HP<DdBall> h = raw_point<DdBall>(*this, keys_[id - n_input_]);
    if (!well_conditioned(h, approx_[id - n_input_].data())) {
      HP<Exact> unused;
      const HP<Exact>& x = exact(id, unused);
      for (int c = 0; c < 4; ++c) h.v[c] = dd_of(x.v[c]);
    }
    const int sw = sign_of(h.v[3]);
    const HP<DdBall>* fresh = &kNoDd;
    if (sw == 1 || sw == -1) {
      if (sw < 0) hp_negate(h);
      fresh = new HP<DdBall>(h);
    }
    const HP<DdBall>* expected = nullptr;
    if (slot.compare_exchange_strong(expected, fresh, std::memory_order_acq_rel)) {
      p = fresh;
    } else {
      if (fresh != &kNoDd) delete fresh;
      p = expected;
    }
  }
  return p == &kNoDd ? nullptr : p;
}

bool quotient_box(const HP<Interval>& p, Box& b) {
  const Interval& w = p.v[3];
  if (!(w.lo > 0) || !std::isfinite(w.hi)) return false;
  for (int k = 0; k < 3; ++k) {
    const Interval& x = p.v[k];
    if (!std::isfinite(x.lo) || !std::isfinite(x.hi)) return false;
    double q1 = x.lo / w.lo, q2 = x.lo / w.hi, q3 = x.hi / w.lo, q4 = x.hi / w.hi;
    double lo = std::min(std::min(q1, q2), std::min(q3, q4));
    double hi = std::max(std::max(q1, q2), std::max(q3, q4));
    b.lo[k] = next_down(lo);
    b.hi[k] = next_up(hi);
  }
  return true;
}

void exact_approx(const HP<Exact>& p, double out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = exact_ratio_to_double(p.v[k], p.v[3]);
}

Box ulps_around(const double a[3]) {
  Box b;
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = next_down(next_down(next_down(a[k])));
    b.hi[k] = next_up(next_up(next_up(a[k])));
  }
  return b;
}

namespace {
// The axis of a plane through three points that share one coordinate (shared_coordinate; three
// non-collinear points share at most one), with its value; -1 if none.
int plane_axis(const double* const p[3], double& value) {
  const int k = shared_coordinate(p, 3);
  if (k >= 0) value = p[0][k];
  return k;
}
}  // namespace

// Points of axis-parallel planes and lines, whose coordinates are input doubles (CAD scenes
// are full of them): three planes x_a = u, x_b = v, x_c = w over distinct axes meet at the
// point with those coordinates; an edge parallel to axis k (its ends share the other two
// coordinates) meets the plane x_k = w at its ends' coordinates with x_k = w. Comparisons
// only.
bool PointTable::axis_point(const PointKey& k, double out[3]) const {
  if (k.kind == static_cast<uint8_t>(PKind::LPI)) {
    const double* t[3];
    plane_points(k.c, t);
    double w;
    const int a = plane_axis(t, w);
    if (a < 0) return false;
    const double *p = soup_->vp(k.a), *q = soup_->vp(k.b);
    for (int j = 0; j < 3; ++j)
      if (j != a && p[j] != q[j]) return false;
    for (int j = 0; j < 3; ++j) out[j] = j == a ? w : p[j];
    return true;
  }
  const double *P1[3], *P2[3], *P3[3];
  plane_points(k.a, P1);
  plane_points(k.b, P2);
  plane_points(k.c, P3);
  double u = 0, v = 0, w = 0;  // (set by plane_axis where it returns an axis)
  const int a = plane_axis(P1, u), b = plane_axis(P2, v), c = plane_axis(P3, w);
  if (a < 0 || b < 0 || c < 0 || a == b || b == c || a == c) return false;
  out[a] = u;
  out[b] = v;
  out[c] = w;
  return true;
}

void PointTable::init_point(size_t i) {
  const PointKey& k = keys_[i];
  double e[3];
  if (axis_point(k, e)) {
    explicit_[i] = 1;
    iv_[i] = hp_input<Interval>(e);
    approx_[i] = {e[0], e[1], e[2]};
    for (int c = 0; c < 3; ++c) box_[i].lo[c] = box_[i].hi[c] = e[c];
    return;
  }
  HP<Interval> iv = raw_point<Interval>(*this, k);
  int sw = sign_of(iv.v[3]);
  if (sw == kUncertain) sw = sign_of(raw_point<Exact>(*this, k).v[3]);
  if (sw == 0) throw InternalError("implicit point at infinity");
  if (sw < 0) hp_negate(iv);
  iv_[i] = iv;
  Box b;
  bool tight = quotient_box(iv, b);
  double a[3];
  if (tight) {
    for (int c = 0; c < 3; ++c) {
      double mx = 0.5 * (iv.v[c].lo + iv.v[c].hi), mw = 0.5 * (iv.v[3].lo + iv.v[3].hi);
      a[c] = mx / mw;
      // wide interval: take the exact value
      if (b.hi[c] - b.lo[c] > 1e-12 * (std::fabs(a[c]) + 1e-300)) tight = false;
    }
  }
  if (!tight) {
    // A wide interval box (nearly parallel planes: W near zero) costs every box filter and
    // every box query after it (rotated CAD: T-junction candidates by the tens of millions).
    // The exact value is within one ulp of its rounding a: the box is a few ulps around a,
    // within the interval box where there is one (both hold the point).
    HP<Exact> tmp;
    exact_approx(exact(n_input_ + static_cast<int32_t>(i), tmp), a);
    Box wide;
    const bool has_wide = quotient_box(iv, wide);
    b = ulps_around(a);
    for (int c = 0; c < 3 && has_wide; ++c) {
      b.lo[c] = std::max(b.lo[c], wide.lo[c]);
      b.hi[c] = std::min(b.hi[c], wide.hi[c]);
    }
  }
  approx_[i] = {a[0], a[1], a[2]};
  box_[i] = b;
}

int32_t PointTable::append(const std::vector<PointKey>& keys, int threads) {
  int32_t first = size();
  size_t old = keys_.size();
  keys_.insert(keys_.end(), keys.begin(), keys.end());
  iv_.resize(keys_.size());
  approx_.resize(keys_.size());
  box_.resize(keys_.size());
  explicit_.resize(keys_.size(), 0);
  for (size_t i = old; i < keys_.size(); ++i) {
    ex_.emplace_back(nullptr);
    dd_.emplace_back(nullptr);
  }
  parallel_for(static_cast<int64_t>(keys.size()), threads,
               [&](int64_t i) { init_point(old + static_cast<size_t>(i)); }, 256);
  return first;
}

void PointTable::approx(int32_t id, double out[3]) const {
  if (id < n_input_) {
    const double* p = soup_->vp(id);
    out[0] = p[0];
    out[1] = p[1];
    out[2] = p[2];
    return;
  }
  const auto& a = approx_[id - n_input_];
  out[0] = a[0];
  out[1] = a[1];
  out[2] = a[2];
}

Box PointTable::box_any(int32_t id) const {
  if (id >= n_input_) return box_[id - n_input_];
  Box b;
  const double* p = soup_->vp(id);
  for (int k = 0; k < 3; ++k) b.lo[k] = b.hi[k] = p[k];
  return b;
}

// ---------------------------------------------------------------- expansion stage

// The exact stage of the predicates on implicit points, in floating-point expansions
// (expansion.hpp) instead of GMP integers. Every predicate is a homogeneous polynomial of
// degree D in the input coordinates the points are built from (a coordinate of an LPI is of
// degree 4, its W of 3; of a TPI 7 and 6; of an input point 1 and 0), so multiplying all those
// coordinates by 2^s (exact) multiplies the value by 2^(sD) and keeps its sign. Expansion
// arithmetic is exact while no product underflows or overflows: if every coordinate x
// involved is a multiple of 2^lo (its lowest set bit) and |x| < 2^hi, every intermediate of
// degree d <= D is a multiple of 2^(d (lo + s)) (two_sum and two_prod keep multiples of the
// operands' common power of two) and below 2^(d (hi + s + 3)) (a factor 4 per degree covers
// the sums and differences). expansion_scale picks s with both within the double range with
// margin, or reports that none exists.
//
// NOT the exact stage of the predicates (they use the GMP coordinates, cached per point):
// measured on Ring - 100 spheres (callgrind, 1 thread) this stage, which rebuilds the points'
// coordinates for every predicate, made the run 896 M -> 1259 M instructions (orient2d's exact
// stage 107 M -> 500 M, det3 of long expansions). It is kept, tested against GMP
// (tests/test_implicit_expansion.cpp), for a version that caches expanded coordinates.
// Building only the cached coordinates in expansions (then converted once to the GMP form)
// was tried and is slower too: Ring - 400, PointTable::exact 635 M -> 1248 M instructions (a
// TPI's coordinates are long expansions, on the heap past 12 components).
namespace {

struct XRange {
  int hi = -100000, lo = 100000;  // over the nonzero coordinates added
  void add(const double* p) {
    for (int k = 0; k < 3; ++k) {
      double x = p[k];
      if (x == 0) continue;
      int e;
      double f = std::frexp(x, &e);  // |x| < 2^e
      long long m = static_cast<long long>(std::ldexp(std::fabs(f), 53));
      int lsb = e - 53 + __builtin_ctzll(static_cast<unsigned long long>(m));
      hi = std::max(hi, e);
      lo = std::min(lo, lsb);
    }
  }
};

// The scale exponent s for a predicate of degree D over the range r; false: none fits.
bool expansion_scale(const XRange& r, int D, int& s) {
  if (!input_filters_enabled()) return false;
  if (r.hi < r.lo) {  // all coordinates zero
    s = 0;
    return true;
  }
  // need D (lo + s) >= -1000 and D (hi + s + 3) <= 960
  int smin = -(1000 / D) - r.lo;
  int smax = 960 / D - r.hi - 3;
  if (smin > smax) return false;
  s = std::max(smin, std::min(0, smax));
  return true;
}

int degree_of(const PointTable& pts, int32_t id) {
  if (pts.is_input(id)) return 0;
  return pts.key(id).kind == static_cast<uint8_t>(PKind::LPI) ? 3 : 6;
}

// The input points (up to 9) that point id is built from.
int defining_points(const PointTable& pts, int32_t id, const double* out[9]) {
  const Soup& s = pts.soup();
  if (pts.is_input(id)) {
    out[0] = s.vp(id);
    return 1;
  }
  const PointKey& k = pts.key(id);
  if (k.kind == static_cast<uint8_t>(PKind::LPI)) {
    out[0] = s.vp(k.a);
    out[1] = s.vp(k.b);
    pts.plane_points(k.c, out + 2);
    return 5;
  }
  pts.plane_points(k.a, out);
  pts.plane_points(k.b, out + 3);
  pts.plane_points(k.c, out + 6);
  return 9;
}

void add_range(const PointTable& pts, int32_t id, XRange& r) {
  const double* q[9];
  int n = defining_points(pts, id, q);
  for (int i = 0; i < n; ++i) r.add(q[i]);
}

struct Scaled {
  double c[3];
  explicit Scaled(const double* p, int s) {
    for (int k = 0; k < 3; ++k) c[k] = std::ldexp(p[k], s);
  }
};

// Homogeneous coordinates (W > 0) of point id with every input coordinate scaled by 2^s.
HP<xp::Num> scaled_point(const PointTable& pts, int32_t id, int s) {
  const double* q[9];
  int n = defining_points(pts, id, q);
  double sc[9][3];
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) sc[i][k] = std::ldexp(q[i][k], s);
  HP<xp::Num> r;
  if (n == 1) {
    r = hp_input<xp::Num>(sc[0]);
  } else if (n == 5) {
    r = hp_lpi<xp::Num>(sc[0], sc[1], sc[2], sc[3], sc[4]);
  } else {
    const double* P1[3] = {sc[0], sc[1], sc[2]};
    const double* P2[3] = {sc[3], sc[4], sc[5]};
    const double* P3[3] = {sc[6], sc[7], sc[8]};
    r = hp_tpi<xp::Num>(P1, P2, P3);
  }
  int sw = r.v[3].sign();
  if (sw == 0) throw InternalError("implicit point at infinity");
  if (sw < 0) hp_negate(r);
  return r;
}

}  // namespace

int side_of_plane_expansion(const PointTable& pts, int32_t t, int32_t id) {
  const Soup& so = pts.soup();
  const int32_t* v = so.tv(t);
  XRange r;
  add_range(pts, id, r);
  for (int i = 0; i < 3; ++i) r.add(so.vp(v[i]));
  int s;
  if (!expansion_scale(r, degree_of(pts, id) + 3, s)) return kUncertain;
  Scaled a(so.vp(v[0]), s), b(so.vp(v[1]), s), c(so.vp(v[2]), s);
  return plane_side_expr(a.c, b.c, c.c, scaled_point(pts, id, s)).sign();
}

int orient2d_expansion(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r3) {
  XRange r;
  add_range(pts, p, r);
  add_range(pts, q, r);
  add_range(pts, r3, r);
  int s;
  int D = degree_of(pts, p) + degree_of(pts, q) + degree_of(pts, r3) + 2;
  if (!expansion_scale(r, D, s)) return kUncertain;
  return orient2d_h_expr(k, scaled_point(pts, p, s), scaled_point(pts, q, s), scaled_point(pts, r3, s))
      .sign();
}

int compare_expansion(const PointTable& pts, int k, int32_t p, int32_t q) {
  XRange r;
  add_range(pts, p, r);
  add_range(pts, q, r);
  int s;
  if (!expansion_scale(r, degree_of(pts, p) + degree_of(pts, q) + 1, s)) return kUncertain;
  HP<xp::Num> P = scaled_point(pts, p, s), Q = scaled_point(pts, q, s);
  return (P.v[k] * Q.v[3] - Q.v[k] * P.v[3]).sign();
}

// ---------------------------------------------------------------- predicates

// Stage 1 of the implicit predicates: the certified coordinate box of each point (it encloses
// the exact point) in interval arithmetic on coordinate differences. Its error grows with the
// distance between the points times the box widths, so it decides far closer configurations
// than determinants of homogeneous coordinates, whose terms do not shrink with the distances.
static inline Interval coord_iv(const Box& b, int k) { return Interval(b.lo[k], b.hi[k]); }

// Stage 0 of side_of_plane: orient3d(a, b, c, m) in doubles for the centre m of the point's
// certified box, with Shewchuk's error bound for that determinant plus what the box adds
// (|N| . r for the exact normal N, bounded by the computed one and its rounding); stage 1's
// intervals decide what this leaves open.
static int side_of_plane_radius_filter(const double* a, const double* b, const double* c,
                                       const Box& bx) {
  constexpr double u = 0x1p-53;
  double m[3], r[3];
  for (int k = 0; k < 3; ++k) {
    m[k] = 0.5 * (bx.lo[k] + bx.hi[k]);
    r[k] = std::max(bx.hi[k] - m[k], m[k] - bx.lo[k]);
  }
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = m[0] - a[0], wy = m[1] - a[1], wz = m[2] - a[2];
  const double m1 = uy * vz, m2 = uz * vy, m3 = uz * vx, m4 = ux * vz, m5 = ux * vy, m6 = uy * vx;
  const double nx = m1 - m2, ny = m3 - m4, nz = m5 - m6;
  const double det = wx * nx + wy * ny + wz * nz;
  const double a1 = std::fabs(m1) + std::fabs(m2), a2 = std::fabs(m3) + std::fabs(m4),
               a3 = std::fabs(m5) + std::fabs(m6);
  const double perm = std::fabs(wx) * a1 + std::fabs(wy) * a2 + std::fabs(wz) * a3;
  if (!(perm >= 1e-280 && perm < 1e300) || !input_filters_enabled()) return kUncertain;
  // (the normal's components: differences, products and a subtraction, each rounded: 8u of
  // their permanents bounds the error; the factor 1 + 64u covers the rounding of e itself)
  double e = 8.0 * u * perm + (std::fabs(nx) + 8 * u * a1) * r[0] + (std::fabs(ny) + 8 * u * a2) * r[1] +
             (std::fabs(nz) + 8 * u * a3) * r[2];
  e = e * (1 + 64 * u) + 1e-300;
  if (!(e < 1e300)) return kUncertain;
  if (det > e) return 1;
  if (-det > e) return -1;
  return kUncertain;
}

int side_of_plane(const PointTable& pts, int32_t t, int32_t id) {
  const Soup& s = pts.soup();
  const int32_t* v = s.tv(t);
  if (pts.is_explicit(id)) return orient3d(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), pts.xyz(id));
  {
    int r0 = side_of_plane_radius_filter(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), pts.box(id));
    if (r0 != kUncertain) return r0;
  }
  {
    const double *a = s.vp(v[0]), *b = s.vp(v[1]), *c = s.vp(v[2]);
    const Box& bx = pts.box(id);
    Interval ax(a[0]), ay(a[1]), az(a[2]);
    Interval e1x = Interval(b[0]) - ax, e1y = Interval(b[1]) - ay, e1z = Interval(b[2]) - az;
    Interval e2x = Interval(c[0]) - ax, e2y = Interval(c[1]) - ay, e2z = Interval(c[2]) - az;
    Interval nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    Interval d = nx * (coord_iv(bx, 0) - ax) + ny * (coord_iv(bx, 1) - ay) + nz * (coord_iv(bx, 2) - az);
    int r0 = sign_of(d);
    if (r0 != kUncertain) return r0;
  }
  int r = sign_of(plane_side_expr(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), pts.ival(id)));
  if (r != kUncertain) return r;
  if (implicit_dd_gate.worth_trying()) {
    r = implicit_dd_gate.outcome(side_of_plane_dd(pts, t, id));
    if (r != kUncertain) return r;
  }
  predicate_counters().implicit_exact.fetch_add(1, std::memory_order_relaxed);
  return side_of_plane_gmp(pts, t, id);
}

int side_of_plane_dd(const PointTable& pts, int32_t t, int32_t id) {
  HP<DdBall> tmp;
  const HP<DdBall>* P = pts.dd(id, tmp);
  if (!P) return kUncertain;
  const Soup& s = pts.soup();
  const int32_t* v = s.tv(t);
  return sign_of(plane_side_expr(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), *P));
}

int side_of_plane_gmp(const PointTable& pts, int32_t t, int32_t id) {
  const Soup& s = pts.soup();
  const int32_t* v = s.tv(t);
  HP<Exact> tmp;
  return sign_of(plane_side_expr(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), pts.exact(id, tmp)));
}

// (LPI keys name their edge (a < b); an input vertex lies on the lines of its edges)
bool on_one_edge_line(const PointTable& pts, int32_t p, int32_t q, int32_t r) {
  const int32_t ids[3] = {p, q, r};
  auto on = [&](int32_t x, int32_t a, int32_t b) {
    if (pts.is_input(x)) return x == a || x == b;
    const PointKey& k = pts.key(x);
    return k.kind == static_cast<uint8_t>(PKind::LPI) && k.a == a && k.b == b;
  };
  for (int32_t x : ids) {
    if (pts.is_input(x) || pts.key(x).kind != static_cast<uint8_t>(PKind::LPI)) continue;
    const PointKey& k = pts.key(x);
    if (on(p, k.a, k.b) && on(q, k.a, k.b) && on(r, k.a, k.b)) return true;
  }
  return false;
}

int orient2d_points(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  int sg = orient2d_points_filtered(pts, k, p, q, r);
  if (sg != kUncertain) return sg;
  return orient2d_points_exact(pts, k, p, q, r);
}

int orient2d_points_exact(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  // (a repeated point: callers ask about segments sharing an end, a polygon's consecutive
  // pieces, where no filter decides the zero)
  if (p == q || q == r || p == r || on_one_edge_line(pts, p, q, r)) return 0;
  if (implicit_dd_gate.worth_trying()) {
    const int s = implicit_dd_gate.outcome(orient2d_dd(pts, k, p, q, r));
    if (s != kUncertain) return s;
  }
  predicate_counters().implicit_exact.fetch_add(1, std::memory_order_relaxed);
  return orient2d_gmp(pts, k, p, q, r);
}

int orient2d_dd(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  HP<DdBall> t1, t2, t3;
  const HP<DdBall>*P = pts.dd(p, t1), *Q = pts.dd(q, t2), *R = pts.dd(r, t3);
  if (!P || !Q || !R) return kUncertain;
  return sign_of(orient2d_h_expr(k, *P, *Q, *R));
}

int orient2d_gmp(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  HP<Exact> t1, t2, t3;
  return sign_of(orient2d_h_expr(k, pts.exact(p, t1), pts.exact(q, t2), pts.exact(r, t3)));
}

// (stage 0 of orient2d_points: implicit_point.hpp)
Ball2 projected_ball(const PointTable& pts, int k, int32_t id) {
  if (!pts.is_explicit(id)) return box_ball(pts.box(id), k);
  Ball2 b;
  for (int x = 0; x < 2; ++x) {
    b.c[x] = pts.xyz(id)[(k + 1 + x) % 3];
    b.r[x] = 0;
  }
  return b;
}

Ball2 box_ball(const Box& bx, int k) {
  Ball2 b;
  for (int x = 0; x < 2; ++x) {
    const int c = (k + 1 + x) % 3;
    b.c[x] = 0.5 * (bx.lo[c] + bx.hi[c]);
    b.r[x] = std::max(bx.hi[c] - b.c[x], b.c[x] - bx.lo[c]);
  }
  return b;
}

int orient2d_ball_filter(const Ball2& p, const Ball2& q, const Ball2& r) {
  constexpr double u = 0x1p-53;
  const double ux = q.c[0] - p.c[0], uy = q.c[1] - p.c[1], vx = r.c[0] - p.c[0], vy = r.c[1] - p.c[1];
  const double l = ux * vy, rr = uy * vx, det = l - rr;
  // errors of the differences: both radii and the rounding of the subtraction
  const double eux = q.r[0] + p.r[0] + u * std::fabs(ux), euy = q.r[1] + p.r[1] + u * std::fabs(uy);
  const double evx = r.r[0] + p.r[0] + u * std::fabs(vx), evy = r.r[1] + p.r[1] + u * std::fabs(vy);
  double e = std::fabs(ux) * evy + std::fabs(vy) * eux + eux * evy + std::fabs(uy) * evx +
             std::fabs(vx) * euy + euy * evx + 3 * u * (std::fabs(l) + std::fabs(rr));
  // (about 20 rounded operations on non-negative terms, and the radii's own rounding:
  // a factor 1 + 64u covers them; the constant covers underflow)
  e = e * (1 + 64 * u) + 1e-300;
  if (!(e < 1e300)) return kUncertain;  // overflow or NaN
  if (det > e) return 1;
  if (-det > e) return -1;
  return kUncertain;
}

int orient2d_points_filtered(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  if (!(pts.is_explicit(p) && pts.is_explicit(q) && pts.is_explicit(r))) {
    int s0 = orient2d_ball_filter(projected_ball(pts, k, p), projected_ball(pts, k, q),
                                  projected_ball(pts, k, r));
    if (s0 != kUncertain) return s0;
  }
  return orient2d_points_past_ball(pts, k, p, q, r);
}

int orient2d_points_from_balls(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r,
                               const Ball2& bp, const Ball2& bq, const Ball2& br) {
  if (!(pts.is_explicit(p) && pts.is_explicit(q) && pts.is_explicit(r))) {
    const int s0 = orient2d_ball_filter(bp, bq, br);
    if (s0 != kUncertain) return s0;
  }
  const int s1 = orient2d_points_past_ball(pts, k, p, q, r);
  return s1 != kUncertain ? s1 : orient2d_points_exact(pts, k, p, q, r);
}

int orient2d_points_past_ball(const PointTable& pts, int k, int32_t p, int32_t q, int32_t r) {
  if (pts.is_explicit(p) && pts.is_explicit(q) && pts.is_explicit(r))
    return orient2d_axis(k, pts.xyz(p), pts.xyz(q), pts.xyz(r));
  {
    int i = (k + 1) % 3, j = (k + 2) % 3;
    auto civ = [&](int32_t id, int c) {
      if (pts.is_explicit(id)) return Interval(pts.xyz(id)[c]);
      return coord_iv(pts.box(id), c);
    };
    Interval px = civ(p, i), py = civ(p, j);
    Interval d = (civ(q, i) - px) * (civ(r, j) - py) - (civ(q, j) - py) * (civ(r, i) - px);
    int s0 = sign_of(d);
    if (s0 != kUncertain) return s0;
  }
  return sign_of(orient2d_h_expr(k, pts.ival(p), pts.ival(q), pts.ival(r)));
}

bool same_point_gmp(const PointTable& pts, int32_t p, int32_t q) {
  HP<Exact> t1, t2;
  const HP<Exact>& P = pts.exact(p, t1);
  const HP<Exact>& Q = pts.exact(q, t2);
  for (int k = 0; k < 3; ++k)
    if (sign_of(P.v[k] * Q.v[3] - Q.v[k] * P.v[3]) != 0) return false;
  return true;
}

bool same_point(const PointTable& pts, int32_t p, int32_t q) {
  if (p == q) return true;
  Box a = pts.box_any(p), b = pts.box_any(q);
  if (!a.overlaps(b)) return false;
  if (pts.is_explicit(p) && pts.is_explicit(q)) {
    const double *x = pts.xyz(p), *y = pts.xyz(q);
    return x[0] == y[0] && x[1] == y[1] && x[2] == y[2];
  }
  return same_point_gmp(pts, p, q);
}

int compare_coord(const PointTable& pts, int k, int32_t p, int32_t q) {
  if (p == q) return 0;
  Box a = pts.box_any(p), b = pts.box_any(q);
  if (a.hi[k] < b.lo[k]) return -1;
  if (b.hi[k] < a.lo[k]) return 1;
  if (pts.is_explicit(p) && pts.is_explicit(q)) {
    double x = pts.xyz(p)[k], y = pts.xyz(q)[k];
    return x < y ? -1 : (x > y ? 1 : 0);
  }
  HP<Interval> P = pts.ival(p), Q = pts.ival(q);
  int r = sign_of(P.v[k] * Q.v[3] - Q.v[k] * P.v[3]);
  if (r != kUncertain) return r;
  if (implicit_dd_gate.worth_trying()) {
    r = implicit_dd_gate.outcome(compare_dd(pts, k, p, q));
    if (r != kUncertain) return r;
  }
  predicate_counters().implicit_exact.fetch_add(1, std::memory_order_relaxed);
  return compare_gmp(pts, k, p, q);
}

int compare_dd(const PointTable& pts, int k, int32_t p, int32_t q) {
  HP<DdBall> t1, t2;
  const HP<DdBall>*X = pts.dd(p, t1), *Y = pts.dd(q, t2);
  if (!X || !Y) return kUncertain;
  return sign_of(X->v[k] * Y->v[3] - Y->v[k] * X->v[3]);
}

int compare_gmp(const PointTable& pts, int k, int32_t p, int32_t q) {
  HP<Exact> t1, t2;
  const HP<Exact>& X = pts.exact(p, t1);
  const HP<Exact>& Y = pts.exact(q, t2);
  return sign_of(X.v[k] * Y.v[3] - Y.v[k] * X.v[3]);
}

int orient3d_ball_filter(const double* a, const double* b, const double* c, const double* centre,
                         const double* radius) {
  constexpr double u = 0x1p-53;
  const RoundedNormal rn(a, b, c);
  const double *n = rn.n, *mag = rn.mag;
  const double wx = centre[0] - a[0], wy = centre[1] - a[1], wz = centre[2] - a[2];
  const double det = wx * n[0] + wy * n[1] + wz * n[2];
  // at the centre: the filter bound of orient3d (each term a difference times a 2 by 2 minor
  // of differences, (7 + 56u) u of the permanent)
  const double perm = std::fabs(wx) * mag[0] + std::fabs(wy) * mag[1] + std::fabs(wz) * mag[2];
  // over the ball: the exact normal is within 4u of the minors' magnitudes of the rounded one
  const double reach = (std::fabs(n[0]) + 4 * u * mag[0]) * radius[0] +
                       (std::fabs(n[1]) + 4 * u * mag[1]) * radius[1] +
                       (std::fabs(n[2]) + 4 * u * mag[2]) * radius[2];
  // (the radii's own rounding and the dozen rounded operations on non-negative terms: a
  // factor 1 + 64u; the constant covers underflow)
  const double e = (8 * u * perm + reach) * (1 + 64 * u) + 1e-300;
  if (!(e < 1e300) || !input_filters_enabled()) return kUncertain;  // overflow, NaN
  if (det > e) return 1;
  if (-det > e) return -1;
  return kUncertain;
}

namespace {
// P's ball for orient3d_ball_filter: false when P's box cannot be formed
bool loose_ball(LoosePoint& P) {
  if (P.ball == 0) {
    Box b;
    P.ball = 2;
    if (quotient_box(P.iv, b)) {
      P.ball = 1;
      for (int k = 0; k < 3; ++k) {
        P.centre[k] = 0.5 * (b.lo[k] + b.hi[k]);
        P.radius[k] = std::max(b.hi[k] - P.centre[k], P.centre[k] - b.lo[k]);
      }
    }
  }
  return P.ball == 1;
}
}  // namespace

int side_of_plane_loose(const double* a, const double* b, const double* c, LoosePoint& P,
                        const MakeFiner& make) {
  if (P.is_explicit) return orient3d(a, b, c, P.xyz);
  if (loose_ball(P)) {
    const int s = orient3d_ball_filter(a, b, c, P.centre, P.radius);
    if (s != kUncertain) return s;
  }
  int r = sign_of(plane_side_expr(a, b, c, P.iv));
  if (r != kUncertain) return r;
  return loose_finer_sign(P, make, [&](const auto& h) { return plane_side_expr(a, b, c, h); });
}

int orient3d_loose(LoosePoint& P, const double* q, const double* a, const double* b,
                   const MakeFiner& make) {
  if (P.is_explicit) return orient3d(P.xyz, q, a, b);
  // (orient3d(P, q, a, b) = -orient3d(q, a, b, P): P moved past three rows)
  if (loose_ball(P)) {
    const int s = orient3d_ball_filter(q, a, b, P.centre, P.radius);
    if (s != kUncertain) return -s;
  }
  int r = sign_of(orient3d_h_expr(P.iv, q, a, b));
  if (r != kUncertain) return r;
  return loose_finer_sign(P, make, [&](const auto& h) { return orient3d_h_expr(h, q, a, b); });
}

}  // namespace ncsg
