// Number types for exact predicates: an outward-rounded interval (the filter) and an exact
// dyadic number (the fallback).
//
// Every predicate in ncsg is a polynomial in the input doubles. It is written once as a
// template over the number type T and evaluated first with T = Interval; if the interval of
// the result excludes zero its sign is the exact sign (the interval encloses the real value).
// Otherwise it is evaluated again with T = Exact, which is exact: every double is a dyadic
// rational m * 2^e and sums and products of dyadics are dyadics (no division is ever needed
// because implicit points use homogeneous coordinates).
#pragma once

#include <gmpxx.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace ncsg {

// ----------------------------------------------------------------- outward rounding

// The next double toward -inf (resp. +inf). With round-to-nearest arithmetic the real
// result of one operation lies between next_down(r) and next_up(r) of the computed r.
inline double next_down(double x) {
  if (!(x == x)) return x;                                  // NaN stays NaN
  if (x == 0) return -std::numeric_limits<double>::denorm_min();
  if (x == -std::numeric_limits<double>::infinity()) return x;
  uint64_t b;
  std::memcpy(&b, &x, 8);
  if (x > 0) --b; else ++b;
  std::memcpy(&x, &b, 8);
  return x;
}

inline double next_up(double x) {
  if (!(x == x)) return x;
  if (x == 0) return std::numeric_limits<double>::denorm_min();
  if (x == std::numeric_limits<double>::infinity()) return x;
  uint64_t b;
  std::memcpy(&b, &x, 8);
  if (x > 0) ++b; else --b;
  std::memcpy(&x, &b, 8);
  return x;
}

// ----------------------------------------------------------------- Interval

struct Interval {
  double lo = 0, hi = 0;
  Interval() = default;
  explicit Interval(double v) : lo(v), hi(v) {}
  Interval(double l, double h) : lo(l), hi(h) {}
};

inline Interval operator+(const Interval& a, const Interval& b) {
  return {next_down(a.lo + b.lo), next_up(a.hi + b.hi)};
}
inline Interval operator-(const Interval& a, const Interval& b) {
  return {next_down(a.lo - b.hi), next_up(a.hi - b.lo)};
}
inline Interval operator-(const Interval& a) { return {-a.hi, -a.lo}; }
inline Interval operator*(const Interval& a, const Interval& b) {
  double p1 = a.lo * b.lo, p2 = a.lo * b.hi, p3 = a.hi * b.lo, p4 = a.hi * b.hi;
  if (std::isnan(p1 + p2 + p3 + p4)) {  // 0*inf or inf-inf: give up (sign undecided)
    double n = std::numeric_limits<double>::quiet_NaN();
    return {n, n};
  }
  double lo = p1, hi = p1;
  lo = p2 < lo ? p2 : lo;
  hi = p2 > hi ? p2 : hi;
  lo = p3 < lo ? p3 : lo;
  hi = p3 > hi ? p3 : hi;
  lo = p4 < lo ? p4 : lo;
  hi = p4 > hi ? p4 : hi;
  return {next_down(lo), next_up(hi)};
}
inline Interval& operator+=(Interval& a, const Interval& b) { return a = a + b; }
inline Interval& operator-=(Interval& a, const Interval& b) { return a = a - b; }
inline Interval& operator*=(Interval& a, const Interval& b) { return a = a * b; }

constexpr int kUncertain = 2;

// Sign of the real value the interval encloses, or kUncertain.
inline int sign_of(const Interval& a) {
  if (a.lo > 0) return 1;
  if (a.hi < 0) return -1;
  if (a.lo == 0 && a.hi == 0) return 0;
  return kUncertain;
}

// ----------------------------------------------------------------- Exact (dyadic)

// m * 2^e with an arbitrary-precision integer m. The operations write into their result
// directly (no temporaries: the exact stage is allocation-bound).
struct Exact {
  mpz_class m;
  long e = 0;
  Exact() = default;
  Exact(const mpz_class& mm, long ee) : m(mm), e(ee) {}
  explicit Exact(double d) {
    if (d == 0) return;
    int ex;
    double f = std::frexp(d, &ex);                      // d = f * 2^ex, 0.5 <= |f| < 1
    long long mant = static_cast<long long>(std::ldexp(f, 53));  // exact: 53-bit integer
    int tz = __builtin_ctzll(static_cast<unsigned long long>(mant < 0 ? -mant : mant));
    m = static_cast<long>(mant >> tz);                  // (fewer bits in every product)
    e = static_cast<long>(ex) - 53 + tz;
  }
};

// r = a + sign * b (r may alias neither a nor b)
inline void exact_add(Exact& r, const Exact& a, const Exact& b, bool subtract) {
  mpz_ptr rm = r.m.get_mpz_t();
  mpz_srcptr am = a.m.get_mpz_t(), bm = b.m.get_mpz_t();
  auto addsub = [&](mpz_ptr out, mpz_srcptr x, mpz_srcptr y) {
    if (subtract) mpz_sub(out, x, y);
    else mpz_add(out, x, y);
  };
  if (a.e == b.e) {
    addsub(rm, am, bm);
    r.e = a.e;
  } else if (a.e > b.e) {
    mpz_mul_2exp(rm, am, static_cast<mp_bitcnt_t>(a.e - b.e));
    addsub(rm, rm, bm);
    r.e = b.e;
  } else {
    mpz_mul_2exp(rm, bm, static_cast<mp_bitcnt_t>(b.e - a.e));
    if (subtract) mpz_sub(rm, am, rm);
    else mpz_add(rm, am, rm);
    r.e = a.e;
  }
}

inline Exact operator+(const Exact& a, const Exact& b) {
  if (sgn(a.m) == 0) return b;
  if (sgn(b.m) == 0) return a;
  Exact r;
  exact_add(r, a, b, false);
  return r;
}
inline Exact operator-(const Exact& a) {
  Exact r;
  mpz_neg(r.m.get_mpz_t(), a.m.get_mpz_t());
  r.e = a.e;
  return r;
}
inline Exact operator-(const Exact& a, const Exact& b) {
  if (sgn(b.m) == 0) return a;
  if (sgn(a.m) == 0) return -b;
  Exact r;
  exact_add(r, a, b, true);
  return r;
}
inline Exact operator*(const Exact& a, const Exact& b) {
  Exact r;
  if (sgn(a.m) == 0 || sgn(b.m) == 0) return r;
  mpz_mul(r.m.get_mpz_t(), a.m.get_mpz_t(), b.m.get_mpz_t());
  r.e = a.e + b.e;
  return r;
}
inline Exact& operator+=(Exact& a, const Exact& b) { return a = a + b; }
inline Exact& operator-=(Exact& a, const Exact& b) { return a = a - b; }
inline Exact& operator*=(Exact& a, const Exact& b) { return a = a * b; }

inline int sign_of(const Exact& a) { return sgn(a.m) > 0 ? 1 : (sgn(a.m) < 0 ? -1 : 0); }

// The double nearest (within one ulp) to num / den (den != 0).
double exact_ratio_to_double(const Exact& num, const Exact& den);

}  // namespace ncsg
