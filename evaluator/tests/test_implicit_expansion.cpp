// The expansion-arithmetic exact stage of the predicates on implicit points (LPIs, TPIs)
// against the GMP path, on random and on exactly degenerate configurations.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "expansion.hpp"
#include "implicit_point.hpp"
#include "mesh.hpp"
#include "predicates.hpp"
#include "test_util.hpp"

using namespace ncsg;

namespace {

// One primitive of the given triangles (no validation: the point table needs only V and T).
Soup soup_of(const std::vector<std::array<double, 9>>& tris) {
  Soup s;
  s.n_prims = 1;
  s.prim_vbegin = {0};
  s.prim_tbegin = {0};
  for (const auto& t : tris) {
    int32_t base = static_cast<int32_t>(s.V.size() / 3);
    for (int k = 0; k < 9; ++k) s.V.push_back(t[k]);
    for (int k = 0; k < 3; ++k) s.T.push_back(base + k);
    s.tri_prim.push_back(0);
    s.tri_orig.push_back(static_cast<int32_t>(s.tri_orig.size()));
    s.adj.insert(s.adj.end(), {-1, -1, -1});
  }
  s.prim_vbegin.push_back(static_cast<int32_t>(s.V.size() / 3));
  s.prim_tbegin.push_back(static_cast<int32_t>(s.T.size() / 3));
  s.names.push_back("p");
  s.inside_out.push_back(0);
  return s;
}

uint8_t kLpi = static_cast<uint8_t>(PKind::LPI), kTpi = static_cast<uint8_t>(PKind::TPI);

// The keys whose point is finite (W != 0, exactly), sorted: the table's input.
std::vector<PointKey> finite_keys(const Soup& s, std::vector<PointKey> keys) {
  std::vector<PointKey> out;
  auto tri = [&](int32_t t, const double* P[3]) {
    for (int k = 0; k < 3; ++k) P[k] = s.vp(s.T[3 * t + k]);
  };
  for (const PointKey& k : keys) {
    HP<Exact> h;
    if (k.kind == kLpi) {
      const double* P[3];
      tri(k.c, P);
      h = hp_lpi<Exact>(s.vp(k.a), s.vp(k.b), P[0], P[1], P[2]);
    } else {
      const double *P1[3], *P2[3], *P3[3];
      tri(k.a, P1);
      tri(k.b, P2);
      tri(k.c, P3);
      h = hp_tpi<Exact>(P1, P2, P3);
    }
    if (sign_of(h.v[3]) != 0) out.push_back(k);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Every predicate on the points of the table: the expansion stage (where its range allows)
// must agree with GMP. Returns the number of exact zeros seen; counts decided/total.
int compare_all(const Soup& s, const PointTable& pts, int& decided, int& total) {
  int zeros = 0;
  const int32_t n = pts.size();
  for (int32_t p = pts.n_input(); p < n; ++p) {
    for (int32_t t = 0; t < s.n_tris(); ++t) {
      int x = side_of_plane_expansion(pts, t, p), g = side_of_plane_gmp(pts, t, p);
      const int d = side_of_plane_dd(pts, t, p);
      CHECK(d == kUncertain || d == g);
      ++total;
      if (x != kUncertain) {
        ++decided;
        CHECK_EQ(x, g);
      }
      CHECK_EQ(side_of_plane(pts, t, p), g);
      zeros += g == 0;
    }
    for (int32_t q = 0; q < n; ++q) {
      for (int k = 0; k < 3; ++k) {
        int x = compare_expansion(pts, k, p, q), g = compare_gmp(pts, k, p, q);
        const int d = compare_dd(pts, k, p, q);
        CHECK(d == kUncertain || d == g);
        ++total;
        if (x != kUncertain) {
          ++decided;
          CHECK_EQ(x, g);
        }
        CHECK_EQ(compare_coord(pts, k, p, q), g);
        zeros += g == 0;
      }
      CHECK_EQ(same_point(pts, p, q), same_point_gmp(pts, p, q));
      for (int32_t r = q + 1; r < n; r += 3) {
        for (int k = 0; k < 3; ++k) {
          int x = orient2d_expansion(pts, k, p, q, r), g = orient2d_gmp(pts, k, p, q, r);
          const int d = orient2d_dd(pts, k, p, q, r);
          CHECK(d == kUncertain || d == g);
          ++total;
          if (x != kUncertain) {
            ++decided;
            CHECK_EQ(x, g);
          }
          CHECK_EQ(orient2d_points(pts, k, p, q, r), g);
          // the filters alone (the radius filter on the box centres, then intervals): the
          // exact sign or undecided, never a wrong sign
          int f = orient2d_points_filtered(pts, k, p, q, r);
          CHECK(f == kUncertain || f == g);
          // and the ball filter alone, as the triangulator calls it first
          int b = orient2d_ball_filter(projected_ball(pts, k, p), projected_ball(pts, k, q),
                                       projected_ball(pts, k, r));
          CHECK(b == kUncertain || b == g);
          zeros += g == 0;
        }
      }
    }
  }
  return zeros;
}

}  // namespace

TEST(expansion_numbers_are_exact) {
  // (a + b)(a - b) - (a^2 - b^2) = 0 exactly, and products of sums against GMP
  Rng rnd;
  for (int it = 0; it < 2000; ++it) {
    double a = (rnd() - 0.5) * std::ldexp(1.0, static_cast<int>(rnd() * 60) - 30);
    double b = (rnd() - 0.5) * std::ldexp(1.0, static_cast<int>(rnd() * 60) - 30);
    double c = rnd() - 0.5;
    xp::Num A(a), B(b), C(c);
    CHECK_EQ(((A + B) * (A - B) - (A * A - B * B)).sign(), 0);
    xp::Num P = (A + B) * (A - C) * (B - C) * (A * B - C) - (A * A * B - C * B) * (A - C);
    Exact Ea(a), Eb(b), Ec(c);
    Exact Q = (Ea + Eb) * (Ea - Ec) * (Eb - Ec) * (Ea * Eb - Ec) - (Ea * Ea * Eb - Ec * Eb) * (Ea - Ec);
    CHECK_EQ(P.sign(), sign_of(Q));
    CHECK_EQ((-P).sign(), -sign_of(Q));
  }
}

TEST(implicit_expansion_agrees_with_gmp_random) {
  Rng rnd;
  int decided = 0, total = 0, zeros = 0;
  for (int scene = 0; scene < 12; ++scene) {
    double scale = std::ldexp(1.0, scene * 6 - 36);
    std::vector<std::array<double, 9>> tris(6);
    for (auto& t : tris)
      for (auto& c : t) {
        c = (rnd() - 0.5) * scale;
        if (scene % 3 == 0) c = std::floor(c / scale * 8) * scale / 8;  // a coarse grid
      }
    Soup s = soup_of(tris);
    PointTable pts(&s);
    std::vector<PointKey> keys;
    for (int32_t t = 0; t < 6; ++t)
      for (int e = 0; e < 3; ++e) keys.push_back({kLpi, 3 * ((t + 1) % 6) + e, 3 * ((t + 1) % 6) + (e + 1) % 3, t});
    for (auto& k : keys)
      if (k.a > k.b) std::swap(k.a, k.b);
    keys.push_back({kTpi, 0, 1, 2});
    keys.push_back({kTpi, 1, 3, 5});
    keys.push_back({kTpi, 2, 4, 5});
    pts.append(finite_keys(s, keys), 1);
    zeros += compare_all(s, pts, decided, total);
  }
  std::printf("  %d of %d decided by expansions, %d exact zeros\n", decided, total, zeros);
  CHECK(decided > total * 9 / 10);
}

// The keys of the scenes of planes through a common point O (below): TPIs of three of them,
// LPIs of the edges of triangle 8 against planes through O, of edges from O against plane 8
// and against plane 6 (through O: the LPI is O), and `more`; the finite ones, sorted.
std::vector<PointKey> concurrent_keys(const Soup& s, std::vector<PointKey> more) {
  std::vector<PointKey> keys = {{kTpi, 5, 6, 7}, {kTpi, 0, 5, 6}, {kTpi, 0, 1, 8},
                                {kTpi, 0, 2, 8}, {kTpi, 2, 5, 8}, {kTpi, 3, 7, 8}};
  for (int e = 0; e < 3; ++e) keys.push_back({kLpi, 24 + e, 24 + (e + 1) % 3, 5 + e});
  keys.push_back({kLpi, 15, 16, 8});
  keys.push_back({kLpi, 15, 16, 6});
  keys.push_back({kLpi, 18, 20, 8});
  keys.insert(keys.end(), more.begin(), more.end());
  for (auto& k : keys)
    if (k.kind == kLpi && k.a > k.b) std::swap(k.a, k.b);
  keys = finite_keys(s, keys);
  CHECK(keys.size() >= 10);
  return keys;
}

TEST(implicit_expansion_agrees_with_gmp_degenerate) {
  // Planes through one common point O: every TPI of them and every LPI of an edge from O with
  // such a plane is O itself (same_point, zero comparisons). Triangles 0..4 contain the line
  // L through O and L2: the TPI of two of them and a third plane lies on L (collinear with
  // the vertices O and L2: orient2d is an exact zero in every projection), and (0,1,8) and
  // (0,2,8) are the same point.
  Rng rnd;
  int decided = 0, total = 0, zeros = 0;
  for (int scene = 0; scene < 8; ++scene) {
    double scale = std::ldexp(1.0, scene * 5 - 20);
    auto r = [&]() { return std::floor((rnd() - 0.5) * 64) / 64 * scale; };
    double O[3] = {r(), r(), r()};
    double L2[3] = {O[0] + 2 * scale, O[1] - scale, O[2] + scale / 2};  // a second point of L
    std::vector<std::array<double, 9>> tris;
    // triangles 0, 1: through O and L2; 2..4: through O and L2 as well (planes containing L)
    for (int j = 0; j < 5; ++j)
      tris.push_back({O[0], O[1], O[2], L2[0], L2[1], L2[2], r(), r(), r()});
    // 5..7: through O only
    for (int j = 0; j < 3; ++j) tris.push_back({O[0], O[1], O[2], r(), r(), r(), r(), r(), r()});
    // 8: a generic triangle
    tris.push_back({r(), r(), r(), r(), r(), r(), r(), r(), r()});
    Soup s = soup_of(tris);
    PointTable pts(&s);
    std::vector<PointKey> keys = concurrent_keys(s, {});
    int32_t first = pts.append(keys, 1);
    zeros += compare_all(s, pts, decided, total);
    // the coincidences are found
    auto id = [&](PointKey k) {
      return first + static_cast<int32_t>(std::lower_bound(keys.begin(), keys.end(), k) - keys.begin());
    };
    CHECK(same_point(pts, id({kTpi, 5, 6, 7}), id({kTpi, 0, 5, 6})));
    CHECK(same_point(pts, id({kTpi, 5, 6, 7}), 0));  // O is vertex 0
    CHECK(same_point(pts, id({kLpi, 15, 16, 6}), 0));
    CHECK(same_point(pts, id({kTpi, 0, 1, 8}), id({kTpi, 0, 2, 8})));
    CHECK_EQ(side_of_plane(pts, 3, id({kTpi, 0, 1, 8})), 0);
    for (int k = 0; k < 3; ++k)
      CHECK_EQ(orient2d_points(pts, k, id({kTpi, 0, 1, 8}), 0, 1), 0);
  }
  std::printf("  %d of %d decided by expansions, %d exact zeros\n", decided, total, zeros);
  CHECK(zeros > 100);
  CHECK(decided > total * 9 / 10);
}

// Near-degenerate: the configuration above with the common point O moved by one ulp in some
// of the triangles (planes through O and L2 that almost, but not exactly, share a line): the
// points are distinct but within rounding of each other, where the floating-point stages
// (the box-centre radius filters of side_of_plane and orient2d, then intervals) must either
// give the exact sign or leave it to the exact stage.
TEST(implicit_filters_near_degenerate) {
  Rng rnd;
  int decided = 0, total = 0, zeros = 0;
  for (int scene = 0; scene < 8; ++scene) {
    double scale = std::ldexp(1.0, scene * 5 - 20);
    auto r = [&]() { return std::floor((rnd() - 0.5) * 64) / 64 * scale + rnd() * scale * 1e-3; };
    double O[3] = {r(), r(), r()};
    double L2[3] = {O[0] + 2 * scale, O[1] - scale, O[2] + scale / 2};
    std::vector<std::array<double, 9>> tris;
    for (int j = 0; j < 5; ++j) {
      double o[3] = {O[0], O[1], O[2]};
      if (j % 2) o[j % 3] = std::nextafter(o[j % 3], 1e300);  // one ulp off
      tris.push_back({o[0], o[1], o[2], L2[0], L2[1], L2[2], r(), r(), r()});
    }
    for (int j = 0; j < 3; ++j) {
      double o[3] = {O[0], O[1], O[2]};
      o[j] = std::nextafter(o[j], -1e300);
      tris.push_back({o[0], o[1], o[2], r(), r(), r(), r(), r(), r()});
    }
    tris.push_back({r(), r(), r(), r(), r(), r(), r(), r(), r()});
    Soup s = soup_of(tris);
    PointTable pts(&s);
    pts.append(concurrent_keys(s, {{kTpi, 1, 3, 8}, {kTpi, 0, 1, 2}, {kLpi, 0, 1, 3}, {kLpi, 3, 4, 0}}), 1);
    zeros += compare_all(s, pts, decided, total);
  }
  std::printf("  %d of %d decided by expansions, %d exact zeros\n", decided, total, zeros);
}

// Rotated CAD: a box and a bar through it sharing two of its face planes, every vertex
// rotated (and rounded) as OpenSCAD's rotate() does. Faces coplanar before rounding are now
// nearly coplanar, and the predicates on their crossing points have nonzero values near 2^-53
// of their terms: the double intervals leave them open, the double-double stage must decide
// nearly all of them, and agree with GMP wherever it decides (compare_all).
TEST(double_double_stage_decides_rotated_near_coplanar_predicates) {
  const double ca = std::cos(0.7853981633974483), sa = std::sin(0.7853981633974483);
  const double cb = std::cos(0.6154797086703874), sb = std::sin(0.6154797086703874);
  auto rot = [&](double x, double y, double z, double* o) {
    const double y1 = ca * y - sa * z, z1 = sa * y + ca * z;  // about x
    o[0] = cb * x + sb * z1;                                   // about y
    o[1] = y1;
    o[2] = -sb * x + cb * z1;
  };
  // two triangles per face: the box [0,1]^3's faces x = 0, x = 1, y = 0; the bar
  // [-0.5,1.5] x [0,0.5] x [0.25,0.75]'s faces y = 0 (the box's plane), z = 0.25, x = -0.5
  const double quads[6][4][3] = {
      {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}},   {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}},
      {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}},   {{-0.5, 0, 0.25}, {1.5, 0, 0.25}, {1.5, 0, 0.75}, {-0.5, 0, 0.75}},
      {{-0.5, 0, 0.25}, {1.5, 0, 0.25}, {1.5, 0.5, 0.25}, {-0.5, 0.5, 0.25}},
      {{-0.5, 0, 0.25}, {-0.5, 0.5, 0.25}, {-0.5, 0.5, 0.75}, {-0.5, 0, 0.75}}};
  std::vector<std::array<double, 9>> tris;
  for (const auto& q : quads)
    for (int h = 0; h < 2; ++h) {
      std::array<double, 9> t;
      const int c[2][3] = {{0, 1, 2}, {0, 2, 3}};
      for (int j = 0; j < 3; ++j) rot(q[c[h][j]][0], q[c[h][j]][1], q[c[h][j]][2], &t[3 * j]);
      tris.push_back(t);
    }
  Soup s = soup_of(tris);
  PointTable pts(&s);
  std::vector<PointKey> keys;
  // the bar's edges against the box's planes and back; TPIs of a bar plane and two box planes
  for (int32_t t = 6; t < 12; ++t)
    for (int e = 0; e < 3; ++e)
      for (int32_t pl : {0, 2, 4}) keys.push_back({kLpi, 3 * t + e, 3 * t + (e + 1) % 3, pl});
  for (int32_t t = 0; t < 6; ++t)
    for (int e = 0; e < 3; ++e)
      for (int32_t pl : {6, 8, 10}) keys.push_back({kLpi, 3 * t + e, 3 * t + (e + 1) % 3, pl});
  for (auto& k : keys)
    if (k.a > k.b) std::swap(k.a, k.b);
  for (int32_t b : {6, 8, 10}) keys.push_back({kTpi, 0, 2, b});
  keys.push_back({kTpi, 2, 8, 10});
  pts.append(finite_keys(s, keys), 1);
  int decided = 0, total = 0;
  compare_all(s, pts, decided, total);
  // the cases this stage is for: the intervals undecided, the exact sign nonzero
  int open = 0, open_decided = 0;
  const int32_t n = pts.size();
  for (int32_t p = pts.n_input(); p < n; ++p)
    for (int32_t q = p + 1; q < n; ++q)
      for (int32_t r = q + 1; r < n; ++r)
        for (int k = 0; k < 3; ++k) {
          if (orient2d_points_filtered(pts, k, p, q, r) != kUncertain) continue;
          if (orient2d_gmp(pts, k, p, q, r) == 0) continue;
          ++open;
          open_decided += orient2d_dd(pts, k, p, q, r) != kUncertain;
        }
  std::printf("  %d of %d nonzero orient2d the intervals leave open decided in double-double\n",
              open_decided, open);
  CHECK(open > 100);
  CHECK(open_decided >= open * 9 / 10);
}

TEST(implicit_expansion_declines_outside_its_range) {
  // A coordinate with a far lower lowest bit (a tiny offset on a unit coordinate) leaves
  // no room for the degree-20 orient2d of three TPIs: the expansion stage declines and the
  // predicate still gives the GMP answer.
  Rng rnd;
  std::vector<std::array<double, 9>> tris(6);
  for (auto& t : tris)
    for (auto& c : t) c = rnd() - 0.5;
  tris[0][0] = 1e-120;
  Soup s = soup_of(tris);
  PointTable pts(&s);
  std::vector<PointKey> keys = {{kTpi, 0, 1, 2}, {kTpi, 0, 3, 4}, {kTpi, 0, 4, 5}};
  int32_t first = pts.append(keys, 1);
  CHECK_EQ(orient2d_expansion(pts, 0, first, first + 1, first + 2), kUncertain);
  CHECK_EQ(orient2d_points(pts, 0, first, first + 1, first + 2),
           orient2d_gmp(pts, 0, first, first + 1, first + 2));
}

// Two of the three points one (the same id): a zero no filter decides (their balls overlap),
// asked of the consecutive sides of a polygon by the general path's constraint tags. It must
// be 0 before the exact stages: no GMP decision counted, whatever the points.
TEST(orient2d_of_a_repeated_point_is_zero_before_the_exact_stages) {
  Rng rnd(7);
  std::vector<std::array<double, 9>> tris(4);
  for (auto& t : tris)
    for (auto& c : t) c = rnd() - 0.5;
  Soup s = soup_of(tris);
  PointTable pts(&s);
  std::vector<PointKey> keys;
  for (int32_t t = 0; t < 4; ++t)
    for (int e = 0; e < 3; ++e) {
      int32_t a = 3 * ((t + 1) % 4) + e, b = 3 * ((t + 1) % 4) + (e + 1) % 3;
      keys.push_back({kLpi, std::min(a, b), std::max(a, b), t});
    }
  pts.append(finite_keys(s, keys), 1);
  CHECK(pts.size() > pts.n_input());
  const uint64_t before = predicate_counters().implicit_exact.load();
  int asked = 0;
  for (int32_t p = pts.n_input(); p < pts.size(); ++p)
    for (int32_t q = 0; q < pts.size(); ++q)
      for (int k = 0; k < 3; ++k) {
        CHECK_EQ(orient2d_points(pts, k, p, p, q), 0);
        CHECK_EQ(orient2d_points(pts, k, p, q, p), 0);
        CHECK_EQ(orient2d_points(pts, k, q, p, p), 0);
        CHECK_EQ(orient2d_points_exact(pts, k, p, q, q), 0);
        asked += 4;
      }
  CHECK_EQ(predicate_counters().implicit_exact.load(), before);
  std::printf("  %d orient2d with a repeated point, none decided past the filters' zero\n", asked);
}

int main() { return run_all_tests(); }
