// Exact floating-point expansion arithmetic (Priest; Shewchuk 1997, "Adaptive precision
// floating-point arithmetic and fast robust geometric predicates"): a number is an unevaluated
// sum of doubles, non-overlapping, in increasing magnitude; sums and products of doubles are
// represented exactly. Valid for round-to-nearest-even IEEE doubles without underflow or
// overflow (callers guarantee the input range, see predicates.hpp).
#pragma once

#include <cstring>
#include <vector>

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

// h = e, with as few components as possible (Shewchuk's Compress); h may alias e. Returns
// the length of h (>= 1).
inline int compress(const double* e, int n, double* h) {
  int bottom = n - 1;
  double Q = e[bottom];
  for (int i = n - 2; i >= 0; --i) {
    double Qn, q;
    fast_two_sum(Q, e[i], Qn, q);
    if (q != 0) {
      h[bottom--] = Qn;
      Q = q;
    } else {
      Q = Qn;
    }
  }
  int top = 0;
  for (int i = bottom + 1; i < n; ++i) {
    double Qn, q;
    fast_two_sum(h[i], Q, Qn, q);
    if (q != 0) h[top++] = q;
    Q = Qn;
  }
  h[top++] = Q;
  return top;
}

// An exact real number as an expansion (a value type for the predicate templates, like
// Interval and Exact in arith.hpp): +, -, * are exact. Short expansions live inline, longer
// ones on the heap. Valid only while no product underflows or overflows: the callers check
// the exponent range of the inputs first (implicit_point.cpp, expansion_scale).
class Num {
 public:
  Num() { buf_[0] = 0; }
  explicit Num(double v) { buf_[0] = v; }
  Num(const Num& o) { assign(o.data(), o.n_); }
  Num& operator=(const Num& o) {
    if (this != &o) assign(o.data(), o.n_);
    return *this;
  }
  int size() const { return n_; }
  const double* data() const { return n_ <= kInline ? buf_ : heap_.data(); }
  int sign() const { return xp::sign(data(), n_); }

  // this = the expansion h[0, n)
  void assign(const double* h, int n) {
    if (n <= kInline) {
      std::memmove(buf_, h, sizeof(double) * n);
    } else {
      heap_.assign(h, h + n);
    }
    n_ = n;
  }

  friend Num operator+(const Num& a, const Num& b) { return add(a, b, false); }
  friend Num operator-(const Num& a, const Num& b) { return add(a, b, true); }
  friend Num operator-(const Num& a) {
    Num r(a);
    double* d = r.n_ <= kInline ? r.buf_ : r.heap_.data();
    negate(d, r.n_);
    return r;
  }
  friend Num operator*(const Num& a, const Num& b) {
    const Num& s = a.n_ <= b.n_ ? a : b;  // the shorter one is scanned
    const Num& l = a.n_ <= b.n_ ? b : a;
    Num r;
    if (s.n_ == 1) {
      if (s.data()[0] == 0) return r;
      std::vector<double>& h = scratch(0, 2 * l.n_);
      int n = scale(l.data(), l.n_, s.data()[0], h.data());
      r.assign(h.data(), n > 8 ? compress(h.data(), n, h.data()) : n);
      return r;
    }
    // sum over the components of s of l * s[i]
    size_t cap = 2 * static_cast<size_t>(l.n_) * s.n_;
    std::vector<double>& acc = scratch(0, cap);
    std::vector<double>& t = scratch(1, 2 * l.n_);
    std::vector<double>& tmp = scratch(2, cap);
    const double* sd = s.data();
    int an = scale(l.data(), l.n_, sd[0], acc.data());
    for (int i = 1; i < s.n_; ++i) {
      int tn = scale(l.data(), l.n_, sd[i], t.data());
      int nn = sum(acc.data(), an, t.data(), tn, tmp.data());
      std::memcpy(acc.data(), tmp.data(), sizeof(double) * nn);
      an = nn;
    }
    r.assign(acc.data(), an > 8 ? compress(acc.data(), an, acc.data()) : an);
    return r;
  }

 private:
  static constexpr int kInline = 12;
  double buf_[kInline];
  std::vector<double> heap_;
  int n_ = 1;

  // Per-thread scratch buffers (no allocation once grown).
  static std::vector<double>& scratch(int which, size_t n) {
    thread_local std::vector<double> bufs[3];
    if (bufs[which].size() < n) bufs[which].resize(n);
    return bufs[which];
  }

  static Num add(const Num& a, const Num& b, bool subtract) {
    const double* bd = b.data();
    std::vector<double>& neg = scratch(1, b.n_);
    if (subtract) {
      for (int i = 0; i < b.n_; ++i) neg[i] = -bd[i];
      bd = neg.data();
    }
    std::vector<double>& h = scratch(0, a.n_ + b.n_);
    int n = sum(a.data(), a.n_, bd, b.n_, h.data());
    Num r;
    r.assign(h.data(), n);
    return r;
  }
};

inline int sign_of(const Num& a) { return a.sign(); }

}  // namespace xp
}  // namespace ncsg
