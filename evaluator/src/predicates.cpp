#include "predicates.hpp"

#include "dd_ball.hpp"
#include "expansion.hpp"

#include <cmath>

namespace ncsg {

PredicateCounters& predicate_counters() {
  static PredicateCounters c;
  return c;
}

double exact_ratio_to_double(const Exact& num, const Exact& den) {
  if (sgn(num.m) == 0) return 0.0;
  mpq_class q(num.m, den.m);
  q.canonicalize();
  // q * 2^(num.e - den.e); scale the rational first so the double conversion keeps precision
  long shift = num.e - den.e;
  // mpq_get_d truncates; the result is within one ulp, which is all we promise.
  mpz_class n = q.get_num(), d = q.get_den();
  long nb = static_cast<long>(mpz_sizeinbase(n.get_mpz_t(), 2));
  long db = static_cast<long>(mpz_sizeinbase(d.get_mpz_t(), 2));
  // bring the quotient near 1 to avoid overflow/underflow in mpq_get_d
  long adj = nb - db;
  if (adj > 0) mpz_mul_2exp(d.get_mpz_t(), d.get_mpz_t(), adj);
  else if (adj < 0) mpz_mul_2exp(n.get_mpz_t(), n.get_mpz_t(), -adj);
  mpq_class r(n, d);
  double v = r.get_d();
  return std::ldexp(v, static_cast<int>(shift + adj));
}

// Static filter constants: a little above Shewchuk's (7+56e)e and (3+16e)e, e = 2^-53.
static constexpr double kO3dBound = 8.0 * 1.1102230246251565e-16;
static constexpr double kO2dBound = 4.0 * 1.1102230246251565e-16;
// Below this permanent, products may have underflowed: go exact.
static constexpr double kTiny = 1e-280;

std::atomic<bool> detail::filters_ok{true};

// The filters' input range: every coordinate 0 or of a magnitude in [kRangeLo, kRangeHi].
static constexpr double kRangeLo = 0x1p-200, kRangeHi = 0x1p200;

void note_input_range(double abs_min_nonzero, double abs_max) {
  if (!(abs_max <= kRangeHi) || !(abs_min_nonzero >= kRangeLo))
    detail::filters_ok.store(false, std::memory_order_relaxed);
}

bool in_filter_range(const double p[3]) {
  for (int k = 0; k < 3; ++k) {
    const double a = std::fabs(p[k]);
    if (a != 0 && !(a >= kRangeLo && a <= kRangeHi)) return false;
  }
  return true;
}

// Exact orient3d in expansion arithmetic (valid in the filters' input range).
static int orient3d_expansion(const double* a, const double* b, const double* c, const double* d) {
  double u[3][2], v[3][2], w[3][2];
  int un[3], vn[3], wn[3];
  auto diff = [](double x, double y, double* out) {
    double hi, lo;
    xp::two_diff(x, y, hi, lo);
    if (lo == 0) {
      out[0] = hi;
      return 1;
    }
    out[0] = lo;
    out[1] = hi;
    return 2;
  };
  for (int k = 0; k < 3; ++k) {
    un[k] = diff(b[k], a[k], u[k]);
    vn[k] = diff(c[k], a[k], v[k]);
    wn[k] = diff(d[k], a[k], w[k]);
  }
  double tmp[256];
  // cofactor of u[k]: v[i] w[j] - v[j] w[i] with (i, j) = ((k+1)%3, (k+2)%3)
  double acc[256];
  int accn = 0;
  for (int k = 0; k < 3; ++k) {
    int i = (k + 1) % 3, j = (k + 2) % 3;
    double p1[16], p2[16], cof[32], term[128];
    int n1 = xp::mul(v[i], vn[i], w[j], wn[j], p1, tmp);
    int n2 = xp::mul(v[j], vn[j], w[i], wn[i], p2, tmp);
    xp::negate(p2, n2);
    int nc = xp::sum(p1, n1, p2, n2, cof);
    int nt = xp::mul(cof, nc, u[k], un[k], term, tmp);
    if (accn == 0) {
      for (int q = 0; q < nt; ++q) acc[q] = term[q];
      accn = nt;
    } else {
      int na = xp::sum(acc, accn, term, nt, tmp);
      for (int q = 0; q < na; ++q) acc[q] = tmp[q];
      accn = na;
    }
  }
  return xp::sign(acc, accn);
}

// The double-double stage (dd_ball.hpp) before the expansions: from the exact differences,
// it decides the nearly degenerate cases (rotated CAD faces: most of what the filter leaves
// there has a nonzero sign), not the exact zeros. Gated (DdGate): coplanar faces off the
// axis planes send it exact zeros only (thingiCSG's 16_Ring5: 176,758, none decided; the
// attempts were 1.16x its time at one thread).
static int orient3d_dd(const double* a, const double* b, const double* c, const double* d) {
  DdBall u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = dd_difference(b[k], a[k]);
    v[k] = dd_difference(c[k], a[k]);
    w[k] = dd_difference(d[k], a[k]);
  }
  return sign_of(det3(u[0], u[1], u[2], v[0], v[1], v[2], w[0], w[1], w[2]));
}

static thread_local DdGate orient3d_dd_gate;

int orient3d_exact(const double* a, const double* b, const double* c, const double* d) {
  if (input_filters_enabled()) {
    if (orient3d_dd_gate.worth_trying()) {
      const int s = orient3d_dd_gate.outcome(orient3d_dd(a, b, c, d));
      if (s != kUncertain) return s;
    }
    predicate_counters().orient3d_exact.fetch_add(1, std::memory_order_relaxed);
    return orient3d_expansion(a, b, c, d);
  }
  predicate_counters().orient3d_exact.fetch_add(1, std::memory_order_relaxed);
  return sign_of(orient3d_expr<Exact>(a, b, c, d));
}

int orient3d_gmp(const double* a, const double* b, const double* c, const double* d) {
  return sign_of(orient3d_expr<Exact>(a, b, c, d));
}

double orient3d_naive(const double* a, const double* b, const double* c, const double* d) {
  double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

// Three of the four points in one axis-parallel plane x_k = w (the faces of CAD inputs,
// where the filter fails because the answer is an exact zero): the determinant is that
// triple's orient2d dropping k times the fourth point's offset along k (the other components
// of the triple's normal vanish), with the sign of the permutation bringing the triple first.
// Both factors are exact without expansions; 2 when no triple shares a coordinate.
static int orient3d_axis_plane(const double* a, const double* b, const double* c, const double* d) {
  auto cmp = [](double x, double y) { return (x > y) - (x < y); };
  for (int k = 0; k < 3; ++k) {
    const bool ab = a[k] == b[k], cd = c[k] == d[k];
    if (ab && b[k] == c[k]) return cmp(d[k], a[k]) * orient2d_axis(k, a, b, c);
    if (ab && b[k] == d[k]) return -cmp(c[k], a[k]) * orient2d_axis(k, a, b, d);
    if (cd && a[k] == c[k]) return cmp(b[k], a[k]) * orient2d_axis(k, a, c, d);
    if (cd && b[k] == c[k]) return -cmp(a[k], b[k]) * orient2d_axis(k, b, c, d);
  }
  return 2;
}

int orient3d(const double* a, const double* b, const double* c, const double* d) {
  double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  double m1 = vy * wz, m2 = vz * wy, m3 = vx * wz, m4 = vz * wx, m5 = vx * wy, m6 = vy * wx;
  double det = ux * (m1 - m2) - uy * (m3 - m4) + uz * (m5 - m6);
  double perm = std::fabs(ux) * (std::fabs(m1) + std::fabs(m2)) +
                std::fabs(uy) * (std::fabs(m3) + std::fabs(m4)) +
                std::fabs(uz) * (std::fabs(m5) + std::fabs(m6));
  if (perm >= kTiny && perm < 1e300 && input_filters_enabled()) {
    double bound = kO3dBound * perm;
    if (det > bound) return 1;
    if (-det > bound) return -1;
  } else if (perm == 0 && std::fabs(ux) + std::fabs(uy) + std::fabs(uz) == 0) {
    return 0;  // a == b exactly
  }
  const int s = orient3d_axis_plane(a, b, c, d);
  if (s != 2) return s;
  return orient3d_exact(a, b, c, d);
}

void orient3d_three(const double* a, const double* b, const double* c, const double* const d[3],
                    int out[3]) {
  // (a plane x_k = w: the signs are comparisons with w -- CAD scenes are full of them)
  for (int k = 0; k < 3; ++k) {
    if (a[k] != b[k] || b[k] != c[k]) continue;
    const int o = orient2d_axis(k, a, b, c);
    for (int i = 0; i < 3; ++i) out[i] = ((d[i][k] > a[k]) - (d[i][k] < a[k])) * o;
    return;
  }
  const RoundedNormal rn(a, b, c);
  const bool filter = input_filters_enabled();
  for (int i = 0; i < 3; ++i) {
    const double wx = d[i][0] - a[0], wy = d[i][1] - a[1], wz = d[i][2] - a[2];
    const double det = wx * rn.n[0] + wy * rn.n[1] + wz * rn.n[2];
    const double perm = std::fabs(wx) * rn.mag[0] + std::fabs(wy) * rn.mag[1] + std::fabs(wz) * rn.mag[2];
    out[i] = 2;
    if (perm >= kTiny && perm < 1e300 && filter) {
      const double bound = kO3dBound * perm;
      if (det > bound) out[i] = 1;
      else if (-det > bound) out[i] = -1;
    }
    if (out[i] == 2) {
      // (as orient3d past its filter)
      out[i] = orient3d_axis_plane(a, b, c, d[i]);
      if (out[i] == 2) out[i] = orient3d_exact(a, b, c, d[i]);
    }
  }
}

template <class T>
static T orient2d_axis_expr(int k, const double* a, const double* b, const double* c) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  T ax(a[i]), ay(a[j]);
  return det2(T(b[i]) - ax, T(b[j]) - ay, T(c[i]) - ax, T(c[j]) - ay);
}

int orient2d_axis_exact(int k, const double* a, const double* b, const double* c) {
  predicate_counters().orient2d_exact.fetch_add(1, std::memory_order_relaxed);
  if (!input_filters_enabled()) return sign_of(orient2d_axis_expr<Exact>(k, a, b, c));
  int i = (k + 1) % 3, j = (k + 2) % 3;
  double ux[2], uy[2], vx[2], vy[2];
  auto diff = [](double x, double y, double* out) {
    double hi, lo;
    xp::two_diff(x, y, hi, lo);
    if (lo == 0) {
      out[0] = hi;
      return 1;
    }
    out[0] = lo;
    out[1] = hi;
    return 2;
  };
  int nux = diff(b[i], a[i], ux), nuy = diff(b[j], a[j], uy);
  int nvx = diff(c[i], a[i], vx), nvy = diff(c[j], a[j], vy);
  double p1[16], p2[16], h[32], tmp[64];
  int n1 = xp::mul(ux, nux, vy, nvy, p1, tmp);
  int n2 = xp::mul(uy, nuy, vx, nvx, p2, tmp);
  xp::negate(p2, n2);
  int n = xp::sum(p1, n1, p2, n2, h);
  return xp::sign(h, n);
}

int orient2d_axis_gmp(int k, const double* a, const double* b, const double* c) {
  return sign_of(orient2d_axis_expr<Exact>(k, a, b, c));
}

int orient2d_axis(int k, const double* a, const double* b, const double* c) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  double ux = b[i] - a[i], uy = b[j] - a[j], vx = c[i] - a[i], vy = c[j] - a[j];
  double l = ux * vy, r = uy * vx;
  double det = l - r;
  double perm = std::fabs(l) + std::fabs(r);
  if (perm >= kTiny && perm < 1e300 && input_filters_enabled()) {
    double bound = kO2dBound * perm;
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return orient2d_axis_exact(k, a, b, c);
}

int orient2d(const double* a, const double* b, const double* c) {
  return orient2d_axis(2, a, b, c);
}

int dominant_axis(const double* a, const double* b, const double* c) {
  double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  double nx = std::fabs(uy * vz - uz * vy), ny = std::fabs(uz * vx - ux * vz),
         nz = std::fabs(ux * vy - uy * vx);
  if (nx >= ny && nx >= nz) return 0;
  return ny >= nz ? 1 : 2;
}

bool collinear3d(const double* a, const double* b, const double* c) {
  int k = dominant_axis(a, b, c);  // a non-zero projection, if any, is almost surely this one
  if (orient2d_axis(k, a, b, c) != 0) return false;
  return orient2d_axis((k + 1) % 3, a, b, c) == 0 && orient2d_axis((k + 2) % 3, a, b, c) == 0;
}

}  // namespace ncsg
