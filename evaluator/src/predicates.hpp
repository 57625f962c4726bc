// Exact orientation predicates on input points (doubles).
//
// Convention (used everywhere in ncsg):
//   orient3d(a, b, c, d) = sign det[b - a; c - a; d - a] = sign (((b-a) x (c-a)) . (d-a)),
//   i.e. positive when d is on the side the normal (b-a)x(c-a) of triangle abc points to.
//   orient2d(a, b, c)    = sign det[b - a; c - a], positive when a, b, c turn counter-clockwise.
//   orient2d_axis(k, ...) is orient2d on the projection that drops coordinate k and keeps
//   coordinates ((k+1)%3, (k+2)%3) in that order, so that for a triangle with normal n the
//   projected orientation is sign(n_k).
//
// Each predicate tries a floating-point evaluation with a static error bound (after
// Shewchuk 1997) and, when that cannot decide, evaluates exactly with dyadic big integers.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>

#include "arith.hpp"

namespace ncsg {

// How often the exact fallback ran (for tests and statistics).
struct PredicateCounters {
  std::atomic<uint64_t> orient3d_exact{0};
  std::atomic<uint64_t> orient2d_exact{0};
  std::atomic<uint64_t> implicit_exact{0};
  std::atomic<uint64_t> dd_decided{0};  // predicates decided by the double-double stage (dd_ball.hpp)
};
PredicateCounters& predicate_counters();

// Where a double-double stage (dd_ball.hpp) keeps failing it is mostly skipped: the cases the
// filters leave open are then exact zeros (CAD scenes without rotations), which only the
// exact stages decide, and each attempt is pure cost. Over windows of 64 attempts: under one
// in 8 decided, the next 448 calls skip the stage (tried again after them). One gate per
// stage and thread (thread_local at its user); only which stage decides depends on it, never
// a sign. outcome() counts the decided ones (dd_decided) and returns the sign it is given.
class DdGate {
 public:
  bool worth_trying() {
    if (skip_ == 0) return true;
    --skip_;
    return false;
  }
  int outcome(int sign) {
    const bool won = sign != kUncertain;
    if (won) predicate_counters().dd_decided.fetch_add(1, std::memory_order_relaxed);
    ++tries_;
    wins_ += won;
    if (tries_ == kWindow) {
      if (wins_ * 8 < tries_) skip_ = 7 * kWindow;
      tries_ = wins_ = 0;
    }
    return sign;
  }

 private:
  static constexpr uint32_t kWindow = 64;
  uint32_t tries_ = 0, wins_ = 0, skip_ = 0;
};

int orient3d(const double* a, const double* b, const double* c, const double* d);
// The normal (b - a) x (c - a) of a plane through input points, rounded: n[i] is a difference
// of two products m - m' of differences, mag[i] = |m| + |m'| (the filters' permanents use it:
// orient3d(a, b, c, d) = (d - a) . n, each term a difference times a 2 by 2 minor).
struct RoundedNormal {
  double n[3], mag[3];
  RoundedNormal(const double* a, const double* b, const double* c) {
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const double m[6] = {uy * vz, uz * vy, uz * vx, ux * vz, ux * vy, uy * vx};
    for (int i = 0; i < 3; ++i) {
      n[i] = m[2 * i] - m[2 * i + 1];
      mag[i] = std::fabs(m[2 * i]) + std::fabs(m[2 * i + 1]);
    }
  }
};
// orient3d(a, b, c, d[i]) for three points, out[i]: the plane's normal (b - a) x (c - a) is
// formed once for the filter (the same bound: each term is still a difference times a 2 by 2
// minor of differences); undecided ones go to orient3d.
void orient3d_three(const double* a, const double* b, const double* c, const double* const d[3],
                    int out[3]);
int orient2d_axis(int k, const double* a, const double* b, const double* c);
int orient2d(const double* a, const double* b, const double* c);  // on (x, y)

// The floating-point filters of orient2d/orient3d on input points assume no product
// underflows or overflows, which holds when every coordinate is 0 or has a magnitude in
// [2^-200, 2^200]. Call this with the input's coordinates' range before any predicate;
// outside that range the filters are switched off for good (every call goes exact).
void note_input_range(double abs_min_nonzero, double abs_max);
// Whether a point made by the caller (not an input vertex: a centre, a centroid) has every
// coordinate 0 or in that range, so the filters hold for it too.
bool in_filter_range(const double p[3]);
namespace detail {
extern std::atomic<bool> filters_ok;  // (predicates.cpp; inline below: it is on every filter's path)
}
inline bool input_filters_enabled() { return detail::filters_ok.load(std::memory_order_relaxed); }

// Exact (no filter) versions: expansion arithmetic in the filters' range, else GMP; and the
// GMP versions alone (for tests).
int orient3d_exact(const double* a, const double* b, const double* c, const double* d);
int orient2d_axis_exact(int k, const double* a, const double* b, const double* c);
int orient3d_gmp(const double* a, const double* b, const double* c, const double* d);
int orient2d_axis_gmp(int k, const double* a, const double* b, const double* c);

// The naive double determinant, no filter (for tests showing where doubles fail).
double orient3d_naive(const double* a, const double* b, const double* c, const double* d);

// Index of the coordinate with the largest |normal component| of triangle abc (approximate,
// fine for choosing a projection: for a non-degenerate triangle that component is exactly
// non-zero).
int dominant_axis(const double* a, const double* b, const double* c);

// True iff a, b, c are exactly collinear (the triangle has zero area).
bool collinear3d(const double* a, const double* b, const double* c);

// The first coordinate k that the n points all share exactly, or -1 (comparisons only). For
// the corners of triangles: they lie in the axis-parallel plane x_k = p[0][k].
inline int shared_coordinate(const double* const* p, int n) {
  for (int k = 0; k < 3; ++k) {
    int i = 1;
    while (i < n && p[i][k] == p[0][k]) ++i;
    if (i == n) return k;
  }
  return -1;
}

// ----------------------------------------------------------------- generic templates

template <class T>
inline T det2(const T& a, const T& b, const T& c, const T& d) {
  return a * d - b * c;
}

template <class T>
inline T det3(const T& a0, const T& a1, const T& a2, const T& b0, const T& b1, const T& b2,
              const T& c0, const T& c1, const T& c2) {
  return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0);
}

template <class T>
inline T orient3d_expr(const double* a, const double* b, const double* c, const double* d) {
  T ax(a[0]), ay(a[1]), az(a[2]);
  T ux = T(b[0]) - ax, uy = T(b[1]) - ay, uz = T(b[2]) - az;
  T vx = T(c[0]) - ax, vy = T(c[1]) - ay, vz = T(c[2]) - az;
  T wx = T(d[0]) - ax, wy = T(d[1]) - ay, wz = T(d[2]) - az;
  return det3(ux, uy, uz, vx, vy, vz, wx, wy, wz);
}

}  // namespace ncsg
