// A double-double number with a rigorous error radius: the filter stage between the
// outward-rounded intervals (arith.hpp) and the exact GMP stage of the predicates on implicit
// points (implicit_point.hpp).
//
// Why: CAD scenes built with rotations are full of predicates that are nearly, not exactly,
// degenerate (faces coplanar before their vertices were rounded). Their value is about 2^-53
// of its terms, below what the double intervals can certify, so they went to GMP, which is
// allocation-bound: OpenSCAD's example024 (a rotated Menger sponge) made 650 K orient2d calls
// in GMP, 97 % of them with a nonzero sign. In double-double the rounding is about 2^-104 of
// the terms, which decides them; exact zeros still go to GMP.
//
// A DdBall is hi + lo (|lo| <= 2^-53 |hi|, exact reals) and err >= 0 with the real value it
// stands for within err of hi + lo. The operations use error-free transformations
// (expansion.hpp: two_sum, two_prod) and bound what they round (u = 2^-53):
//   a + b: (s, e) = two_sum(a.hi, b.hi) exactly; t = e + (a.lo + b.lo) rounds twice, by at
//          most 3u (|a.lo| + |b.lo| + |e|); (hi, lo) = two_sum(s, t) exactly.
//   a * b: (p, e) = two_prod(a.hi, b.hi) exactly; t = e + (a.hi b.lo + a.lo b.hi) leaves out
//          a.lo b.lo and rounds four times, by at most 5u (|a.hi b.lo| + |a.lo b.hi| + |e|);
//          the radii propagate as |a| b.err + |b| a.err + a.err b.err.
// Every new radius is a sum of non-negative terms of a dozen rounded operations, multiplied by
// 1 + 16u, which covers them. Underflow makes the transformations inexact by a few 2^-1075
// per operation: kEta is added to every radius. Overflow gives inf or NaN, which sign_of
// reports as undecided. No epsilon decides a sign: sign_of returns one only where the whole
// ball lies on that side of zero, and an exact zero only for exact operands.
#pragma once

#include <cmath>
#include <limits>

#include "arith.hpp"
#include "expansion.hpp"

namespace ncsg {

struct DdBall {
  double hi = 0, lo = 0, err = 0;
  DdBall() = default;
  explicit DdBall(double d) : hi(d) {}
};

namespace dd_detail {
constexpr double kU = 0x1p-53;
constexpr double kEta = 0x1p-1000;
constexpr double kGrow = 1 + 16 * kU;
}  // namespace dd_detail

inline DdBall operator+(const DdBall& a, const DdBall& b) {
  using namespace dd_detail;
  double s, e;
  xp::two_sum(a.hi, b.hi, s, e);
  const double t = e + (a.lo + b.lo);
  DdBall r;
  xp::two_sum(s, t, r.hi, r.lo);
  r.err = (a.err + b.err + 3 * kU * (std::fabs(a.lo) + std::fabs(b.lo) + std::fabs(e)) + kEta) * kGrow;
  return r;
}

inline DdBall operator-(const DdBall& a) {
  DdBall r;
  r.hi = -a.hi;
  r.lo = -a.lo;
  r.err = a.err;
  return r;
}

inline DdBall operator-(const DdBall& a, const DdBall& b) { return a + (-b); }

inline DdBall operator*(const DdBall& a, const DdBall& b) {
  using namespace dd_detail;
  double p, e;
  xp::two_prod(a.hi, b.hi, p, e);
  const double c1 = a.hi * b.lo, c2 = a.lo * b.hi;
  const double t = e + (c1 + c2);
  DdBall r;
  xp::two_sum(p, t, r.hi, r.lo);
  const double ma = std::fabs(a.hi) + std::fabs(a.lo), mb = std::fabs(b.hi) + std::fabs(b.lo);
  const double rounding = 2 * std::fabs(a.lo * b.lo) + 5 * kU * (std::fabs(c1) + std::fabs(c2) + std::fabs(e));
  r.err = (ma * b.err + mb * a.err + a.err * b.err + rounding + kEta) * kGrow;
  return r;
}

inline DdBall& operator+=(DdBall& a, const DdBall& b) { return a = a + b; }
inline DdBall& operator-=(DdBall& a, const DdBall& b) { return a = a - b; }
inline DdBall& operator*=(DdBall& a, const DdBall& b) { return a = a * b; }

// The sign of every real within err of hi + lo, or kUncertain (also on overflow: inf, NaN).
// (|lo| <= u |hi|: hi + lo has hi's sign and more than half its magnitude)
inline int sign_of(const DdBall& a) {
  if (!(std::isfinite(a.hi) && std::isfinite(a.err))) return kUncertain;
  if (a.err == 0 && a.hi == 0 && a.lo == 0) return 0;
  if (0.5 * a.hi > a.err) return 1;
  if (-0.5 * a.hi > a.err) return -1;
  return kUncertain;
}

// x - y exactly (two_diff: hi + lo is the difference, no radius).
inline DdBall dd_difference(double x, double y) {
  DdBall r;
  xp::two_diff(x, y, r.hi, r.lo);
  return r;
}

// An exact dyadic number rounded to a DdBall (its error radius below 2^-104 of it): for
// implicit points whose double-double coordinates came out ill-conditioned (an edge nearly in
// the plane it crosses: W and the numerators are differences of nearly equal terms), their
// exact coordinates rounded once. err = inf (undecided everywhere) outside the double range.
inline DdBall dd_of(const Exact& x) {
  using namespace dd_detail;
  DdBall r;
  mpz_srcptr m = x.m.get_mpz_t();
  if (mpz_sgn(m) == 0) return r;
  long ehi;
  const double dhi = mpz_get_d_2exp(&ehi, m);  // m = dhi 2^ehi + rest, dhi truncated to 53 bits
  if (!(ehi + x.e > -900 && ehi + x.e < 900)) {
    r.err = std::numeric_limits<double>::infinity();
    return r;
  }
  double hi = std::ldexp(dhi, static_cast<int>(ehi + x.e)), lo = 0, err = 0;
  if (ehi > 53) {
    mpz_class rest;
    mpz_set_d(rest.get_mpz_t(), std::ldexp(dhi, 53));
    mpz_mul_2exp(rest.get_mpz_t(), rest.get_mpz_t(), static_cast<mp_bitcnt_t>(ehi - 53));
    mpz_sub(rest.get_mpz_t(), m, rest.get_mpz_t());  // |rest| < 2^(ehi - 53)
    if (mpz_sgn(rest.get_mpz_t()) != 0) {
      long elo;
      const double dlo = mpz_get_d_2exp(&elo, rest.get_mpz_t());  // truncated: off by < 2^(elo - 53)
      lo = std::ldexp(dlo, static_cast<int>(elo + x.e));
      err = std::ldexp(1.0, static_cast<int>(elo - 53 + x.e)) + kEta;
    }
  }
  xp::two_sum(hi, lo, r.hi, r.lo);
  r.err = err;
  return r;
}

}  // namespace ncsg
