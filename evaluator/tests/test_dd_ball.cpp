// DdBall (dd_ball.hpp): every operation's ball holds the exact value (checked exactly in GMP),
// across the exponent range, into underflow, and undecided on overflow.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "arith.hpp"
#include "dd_ball.hpp"
#include "predicates.hpp"
#include "test_util.hpp"

using namespace ncsg;

namespace {

// An exact value with the DdBall computed alongside it.
struct Pair {
  Exact x;
  DdBall d;
};

Pair of(double v) { return {Exact(v), DdBall(v)}; }
Pair add(const Pair& a, const Pair& b) { return {a.x + b.x, a.d + b.d}; }
Pair sub(const Pair& a, const Pair& b) { return {a.x - b.x, a.d - b.d}; }
Pair mul(const Pair& a, const Pair& b) { return {a.x * b.x, a.d * b.d}; }

Exact abs_exact(const Exact& a) { return sign_of(a) < 0 ? -a : a; }

// |x - (hi + lo)| <= err, exactly
bool encloses(const Pair& p) {
  if (!std::isfinite(p.d.hi) || !std::isfinite(p.d.err)) return true;  // (undecided: nothing claimed)
  const Exact dev = abs_exact(p.x - (Exact(p.d.hi) + Exact(p.d.lo)));
  return sign_of(Exact(p.d.err) - dev) >= 0;
}

// A sign the ball gives is the exact one.
bool sign_right(const Pair& p) {
  const int s = sign_of(p.d);
  return s == kUncertain || s == sign_of(p.x);
}

}  // namespace

TEST(dd_ball_encloses_the_exact_value_of_random_expressions) {
  Rng rnd(0x9E3779B97F4A7C15ull);
  int decided = 0, total = 0;
  for (int it = 0; it < 3000; ++it) {
    // operands of one scale (as a predicate's coordinates are), some nearly cancelling
    const int e = static_cast<int>(rnd() * 400) - 200;
    std::vector<Pair> v;
    for (int j = 0; j < 6; ++j) v.push_back(of((rnd() - 0.5) * std::ldexp(1.0, e)));
    v.push_back(of(std::nextafter(v[0].d.hi, 1e300)));  // one ulp from v[0]
    // a determinant-like chain: differences, products, sums (degree up to 6)
    Pair d1 = sub(v[6], v[0]), d2 = sub(v[1], v[2]), d3 = sub(v[3], v[4]);
    Pair m = sub(mul(d2, d3), mul(v[5], d1));
    Pair deep = sub(mul(mul(m, m), add(d2, d3)), mul(mul(d1, d2), mul(d3, v[5])));
    for (const Pair* p : {&d1, &d2, &d3, &m, &deep}) {
      CHECK(encloses(*p));
      CHECK(sign_right(*p));
      ++total;
      decided += sign_of(p->d) != kUncertain;
    }
    // an exact zero is never given a sign: (a + b)(a - b) - (a a - b b)
    Pair z = sub(mul(add(v[1], v[2]), sub(v[1], v[2])), sub(mul(v[1], v[1]), mul(v[2], v[2])));
    CHECK_EQ(sign_of(z.x), 0);
    CHECK(sign_of(z.d) == kUncertain || sign_of(z.d) == 0);
  }
  std::printf("  %d of %d signs decided\n", decided, total);
  CHECK(decided > total * 9 / 10);
}

TEST(dd_ball_decides_what_double_intervals_cannot) {
  // (a + b) - a - b with a >> b, and products of values one ulp apart: the double intervals
  // straddle zero, the double-double ball does not
  Rng rnd(0x9E3779B97F4A7C15ull);
  int interval_decided = 0, dd_decided = 0;
  for (int it = 0; it < 1000; ++it) {
    const double a = 1 + rnd(), b = std::nextafter(a, 2.0), c = 1 + rnd();
    Pair P = sub(mul(of(a), of(c)), mul(of(b), of(c)));  // (a - b) c, of 2^-52 relative size
    Interval I = Interval(a) * Interval(c) - Interval(b) * Interval(c);
    interval_decided += sign_of(I) != kUncertain;
    dd_decided += sign_of(P.d) != kUncertain;
    CHECK(encloses(P));
    CHECK(sign_right(P));
  }
  CHECK_EQ(interval_decided, 0);
  CHECK_EQ(dd_decided, 1000);
}

TEST(dd_ball_stays_rigorous_into_underflow) {
  // products of values near 2^-540 fall below the normal range; the balls widen (kEta) but
  // still hold the exact value
  Rng rnd(0x9E3779B97F4A7C15ull);
  for (int it = 0; it < 500; ++it) {
    Pair a = of((rnd() + 0.5) * 0x1p-540), b = of((rnd() - 0.5) * 0x1p-540), c = of(rnd() - 0.5);
    Pair p = mul(mul(a, b), c);
    Pair q = sub(p, mul(mul(b, a), c));  // an exact zero in underflow
    CHECK(encloses(p));
    CHECK(encloses(q));
    CHECK(sign_right(p));
    CHECK(sign_of(q.d) == kUncertain || sign_of(q.d) == 0);
  }
}

TEST(dd_ball_overflow_is_undecided) {
  Pair a = of(0x1p600), b = of(0x1p500);
  Pair p = mul(a, b);
  CHECK_EQ(sign_of(p.d), kUncertain);
  CHECK_EQ(sign_of(DdBall(std::numeric_limits<double>::quiet_NaN())), kUncertain);
}

TEST(dd_of_exact_rounds_within_its_radius) {
  Rng rnd(0x9E3779B97F4A7C15ull);
  for (int it = 0; it < 2000; ++it) {
    // long exact values: products of a few doubles of mixed scales
    Exact x(1.0);
    const int n = 1 + static_cast<int>(rnd() * 6);
    for (int j = 0; j < n; ++j) x = x * Exact((rnd() - 0.5) * std::ldexp(1.0, static_cast<int>(rnd() * 80) - 40)) + Exact(rnd() * 1e-30);
    const DdBall d = dd_of(x);
    const Pair p{x, d};
    CHECK(encloses(p));
    CHECK(sign_right(p));
    CHECK_EQ(sign_of(d), sign_of(x));  // (far from zero relative to its radius)
    CHECK(std::fabs(d.lo) <= 0x1p-52 * std::fabs(d.hi));
  }
  CHECK_EQ(sign_of(dd_of(Exact())), 0);
}

TEST(dd_gate_skips_a_stage_that_keeps_failing_and_tries_it_again) {
  DdGate failing;
  for (int i = 0; i < 64; ++i) {
    CHECK(failing.worth_trying());
    CHECK_EQ(failing.outcome(kUncertain), kUncertain);
  }
  int skipped = 0;
  while (!failing.worth_trying()) ++skipped;
  CHECK_EQ(skipped, 448);
  DdGate deciding;  // one in four decided: never skipped
  for (int i = 0; i < 1000; ++i) {
    CHECK(deciding.worth_trying());
    CHECK_EQ(deciding.outcome(i % 4 == 0 ? 1 : kUncertain), i % 4 == 0 ? 1 : kUncertain);
  }
}

int main() { return run_all_tests(); }
