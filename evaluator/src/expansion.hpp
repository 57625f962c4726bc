// Exact floating-point expansion arithmetic (Priest; Shewchuk 1997, "Adaptive precision
// floating-point arithmetic and fast robust geometric predicates"): a number is an unevaluated
// sum of doubles, non-overlapping, in increasing magnitude; sums and products of doubles are
// represented exactly. Valid for round-to-nearest-even IEEE doubles without underflow or
// overflow (callers guarantee the input range, see predicates.hpp).
#pragma once

namespace ncsg {
namespace xp {

inline void fast_two_sum(double a, double b, double& x, double& y) {  // |a| >= |b|
  x = a + b;
  double bv = x - a;
  y = b - bv;
}

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  double bv = x - a;
  double av = x - bv;
  double br = b - bv;
  double ar = a - av;
  y = ar + br;
}

inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  double bv = a - x;
  double av = x + bv;
  double br = bv - b;
  double ar = a - av;
  y = ar + br;
}

inline void split(double a, double& hi, double& lo) {
  const double splitter = 134217729.0;  // 2^27 + 1
  double c = splitter * a;
  double abig = c - a;
  hi = c - abig;
  lo = a - hi;
}

inline void two_prod(double a, double b, double& x, double& y) {
  x = a * b;
  double ahi, alo, bhi, blo;
  split(a, ahi, alo);
  split(b, bhi, blo);
  double err1 = x - ahi * bhi;
  double err2 = err1 - alo * bhi;
  double err3 = err2 - ahi * blo;
  y = alo * blo - err3;
}

// h = e * b (zero components eliminated); returns the length of h (>= 1).
inline int scale(const double* e, int n, double b, double* h) {
  double Q, hh;
  two_prod(e[0], b, Q, hh);
  int k = 0;
  if (hh != 0) h[k++] = hh;
  for (int i = 1; i < n; ++i) {
    double p1, p0, sum;
    two_prod(e[i], b, p1, p0);
    two_sum(Q, p0, sum, hh);
    if (hh != 0) h[k++] = hh;
    fast_two_sum(p1, sum, Q, hh);
    if (hh != 0) h[k++] = hh;
  }
  if (Q != 0 || k == 0) h[k++] = Q;
  return k;
}

// h = e + f (zero components eliminated); returns the length of h (>= 1).
inline int sum(const double* e, int elen, const double* f, int flen, double* h) {
  int ei = 0, fi = 0, k = 0;
  double en = e[0], fn = f[0], Q, Qn, hh;
  auto nexte = [&]() { ++ei; en = ei < elen ? e[ei] : 0.0; };
  auto nextf = [&]() { ++fi; fn = fi < flen ? f[fi] : 0.0; };
  if ((fn > en) == (fn > -en)) {
    Q = en;
    nexte();
  } else {
    Q = fn;
    nextf();
  }
  if (ei < elen && fi < flen) {
    if ((fn > en) == (fn > -en)) {
      fast_two_sum(en, Q, Qn, hh);
      nexte();
    } else {
      fast_two_sum(fn, Q, Qn, hh);
      nextf();
    }
    Q = Qn;
    if (hh != 0) h[k++] = hh;
    while (ei < elen && fi < flen) {
      if ((fn > en) == (fn > -en)) {
        two_sum(Q, en, Qn, hh);
        nexte();
      } else {
        two_sum(Q, fn, Qn, hh);
        nextf();
      }
      Q = Qn;
      if (hh != 0) h[k++] = hh;
    }
  }
  while (ei < elen) {
    two_sum(Q, en, Qn, hh);
    nexte();
    Q = Qn;
    if (hh != 0) h[k++] = hh;
  }
  while (fi < flen) {
    two_sum(Q, fn, Qn, hh);
    nextf();
    Q = Qn;
    if (hh != 0) h[k++] = hh;
  }
  if (Q != 0 || k == 0) h[k++] = Q;
  return k;
}

// h = e * f; tmp needs room for 2 * |e| * |f| doubles, h likewise.
inline int mul(const double* e, int n, const double* f, int m, double* h, double* tmp) {
  int hl = scale(e, n, f[0], h);
  for (int i = 1; i < m; ++i) {
    double t[64];
    int tl = scale(e, n, f[i], t);
    int nl = sum(h, hl, t, tl, tmp);
    for (int j = 0; j < nl; ++j) h[j] = tmp[j];
    hl = nl;
  }
  return hl;
}

inline void negate(double* e, int n) {
  for (int i = 0; i < n; ++i) e[i] = -e[i];
}

inline int sign(const double* e, int n) {
  double top = e[n - 1];
  return top > 0 ? 1 : (top < 0 ? -1 : 0);
}

}  // namespace xp
}  // namespace ncsg
