// Exact predicates on hand-made degenerate inputs.
#include <cmath>
#include <cstring>

#include "implicit_point.hpp"
#include "mesh.hpp"
#include "predicates.hpp"
#include "test_util.hpp"
#include "tritri.hpp"

using namespace ncsg;

namespace {

// A soup from explicit triangles (no validation), one primitive per triangle list.
Soup make_soup(const std::vector<std::vector<std::array<double, 9>>>& prims) {
  Soup s;
  s.n_prims = static_cast<int>(prims.size());
  s.prim_vbegin.push_back(0);
  s.prim_tbegin.push_back(0);
  for (size_t p = 0; p < prims.size(); ++p) {
    for (const auto& t : prims[p]) {
      int32_t base = static_cast<int32_t>(s.V.size() / 3);
      for (int k = 0; k < 9; ++k) s.V.push_back(t[k]);
      for (int k = 0; k < 3; ++k) s.T.push_back(base + k);
      s.tri_prim.push_back(static_cast<int32_t>(p));
      s.tri_orig.push_back(static_cast<int32_t>(s.tri_orig.size()));
      s.adj.insert(s.adj.end(), {-1, -1, -1});
    }
    s.prim_vbegin.push_back(static_cast<int32_t>(s.V.size() / 3));
    s.prim_tbegin.push_back(static_cast<int32_t>(s.T.size() / 3));
    s.names.push_back("p" + std::to_string(p));
    s.inside_out.push_back(0);
  }
  return s;
}

// xorshift64: the same numbers on every platform
struct Xorshift {
  uint64_t s;
  uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1p-53; }  // [0, 1)
};

double bump(double x, int ulps) {
  for (int i = 0; i < ulps; ++i) x = std::nextafter(x, 1e300);
  for (int i = 0; i < -ulps; ++i) x = std::nextafter(x, -1e300);
  return x;
}

}  // namespace

TEST(orient3d_exactly_coplanar) {
  double a[3] = {1, 2, 3}, b[3] = {5, 7, 11}, c[3] = {-2, 4, 9};
  double d[3];
  for (int k = 0; k < 3; ++k) d[k] = a[k] + 0.5 * (b[k] - a[k]) + 0.25 * (c[k] - a[k]);  // exact
  CHECK_EQ(orient3d(a, b, c, d), 0);
  CHECK_EQ(orient3d(a, b, c, a), 0);
  double up[3] = {d[0], d[1], bump(d[2], 1)};
  double dn[3] = {d[0], d[1], bump(d[2], -1)};
  CHECK(orient3d(a, b, c, up) == -orient3d(a, b, c, dn));
  CHECK(orient3d(a, b, c, up) != 0);
  CHECK_EQ(orient3d(a, b, c, up), orient3d_exact(a, b, c, up));
}

TEST(orient3d_with_three_points_in_an_axis_parallel_plane_agrees_with_gmp) {
  // every way three of the four points can share a coordinate, on the plane and a few ulps
  // off it, against the GMP determinant
  uint64_t seed = 12345;
  auto rnd = [&]() {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(static_cast<int64_t>(seed >> 40) % 2001 - 1000) / 64.0;
  };
  int zeros = 0, nonzeros = 0;
  for (int it = 0; it < 4000; ++it) {
    double p[4][3];
    for (auto& q : p)
      for (double& x : q) x = rnd();
    const int k = it % 3, skip = (it / 3) % 4, ulps = (it / 12) % 3 - 1;
    const double w = p[(skip + 1) % 4][k];
    for (int i = 0; i < 4; ++i)
      if (i != skip) p[i][k] = w;
    if (it % 5 == 0) p[skip][k] = bump(w, ulps);  // the fourth point on the plane or next to it
    if (it % 7 == 0) std::memcpy(p[(skip + 2) % 4], p[(skip + 1) % 4], sizeof p[0]);  // repeated
    const int got = orient3d(p[0], p[1], p[2], p[3]);
    CHECK_EQ(got, orient3d_gmp(p[0], p[1], p[2], p[3]));
    (got == 0 ? zeros : nonzeros)++;
  }
  CHECK(zeros > 100 && nonzeros > 100);
}

TEST(orient3d_filter_falls_back_where_doubles_fail) {
  // Points nearly on a plane, perturbed by a few ulps: the naive determinant has the wrong
  // sign for some; the filtered predicate must agree with the exact one on all of them and
  // must have used the stages past the double filter (double-double, then expansions).
  double a[3] = {0.5, 0.5, 0.5}, b[3] = {12.1, 12.1, 12.3}, c[3] = {24.7, 24.3, 24.1};
  double base[3];
  for (int k = 0; k < 3; ++k) base[k] = a[k] + (b[k] - a[k]) * 0.37 + (c[k] - a[k]) * 0.21;
  auto past_filter = [] { return predicate_counters().orient3d_exact.load() + predicate_counters().dd_decided.load(); };
  uint64_t before = past_filter();
  int naive_wrong = 0, total = 0;
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j) {
      double d[3] = {bump(base[0], i), bump(base[1], j), base[2]};
      int ex = orient3d_exact(a, b, c, d);
      int fi = orient3d(a, b, c, d);
      double nv = orient3d_naive(a, b, c, d);
      int ns = nv > 0 ? 1 : (nv < 0 ? -1 : 0);
      CHECK_EQ(fi, ex);
      if (ns != ex) ++naive_wrong;
      ++total;
    }
  std::printf("  naive wrong on %d of %d near-coplanar points\n", naive_wrong, total);
  CHECK(naive_wrong > 0);
  CHECK(past_filter() > before + static_cast<uint64_t>(total));
}

TEST(orient3d_nearly_parallel_planes) {
  // Two planes at an angle of ~1e-17: z = 0 and the plane through (0,0,0), (1,0,0),
  // (0, 1, 2^-60). Points of the second plane far out are on the positive side of the first.
  double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0};
  double p[3] = {0.3, 1e3, std::ldexp(1e3, -60)};  // on the tilted plane, above z = 0
  CHECK_EQ(orient3d(a, b, c, p), 1);
  double q[3] = {0.3, 1e3, -std::ldexp(1e3, -60)};
  CHECK_EQ(orient3d(a, b, c, q), -1);
  double big[3] = {3e15, 1e15, 0};
  double big2[3] = {3e15 + 1, 1e15, 0};
  double tiny[3] = {3e15, 1e15 + 1, std::ldexp(1.0, -1000)};
  CHECK_EQ(orient3d(big, big2, tiny, a), orient3d_exact(big, big2, tiny, a));
}

TEST(orient2d_collinear_and_ulps) {
  double p[3] = {0.5, 0.5, 0}, q[3] = {12, 12, 0}, r[3] = {24, 24, 0};
  CHECK_EQ(orient2d(p, q, r), 0);
  int wrong = 0;
  for (int i = -16; i <= 16; ++i)
    for (int j = -16; j <= 16; ++j) {
      double pp[3] = {bump(0.5, i), bump(0.5, j), 0};
      CHECK_EQ(orient2d(pp, q, r), orient2d_axis_exact(2, pp, q, r));
      double naive = (q[0] - pp[0]) * (r[1] - pp[1]) - (q[1] - pp[1]) * (r[0] - pp[0]);
      int ns = naive > 0 ? 1 : (naive < 0 ? -1 : 0);
      if (ns != orient2d_axis_exact(2, pp, q, r)) ++wrong;
    }
  std::printf("  naive orient2d wrong on %d of %d\n", wrong, 33 * 33);
}

TEST(implicit_points_lie_on_their_planes) {
  // An edge crossing a triangle's plane: the LPI is exactly on that plane and on the edge's
  // line; the interval filter cannot decide that, the exact fallback must.
  Soup s = make_soup({{{0.1, 0.2, -0.7, 1.3, 0.45, 0.9, -0.3, 1.1, 0.35}},
                      {{0.3, 0.3, 0.1, 0.5, 0.6, -0.2, 0.21, 0.77, 0.4}},
                      {{-0.5, 0.31, 0.2, 1.5, 0.33, 0.25, 0.3, 0.4, -1.0}}});
  PointTable pts(&s);
  // edge (0,1) of triangle 0 against the plane of triangle 1; TPI of the three planes
  std::vector<PointKey> keys{{static_cast<uint8_t>(PKind::LPI), 0, 1, 1},
                             {static_cast<uint8_t>(PKind::TPI), 0, 1, 2}};
  int32_t first = pts.append(keys, 1);
  int32_t lpi = first, tpi = first + 1;
  CHECK_EQ(side_of_plane(pts, 1, lpi), 0);
  CHECK(side_of_plane(pts, 2, lpi) != 0);
  for (int k = 0; k < 3; ++k) CHECK_EQ(orient2d_points(pts, k, 0, 1, lpi), 0);
  for (int t = 0; t < 3; ++t) CHECK_EQ(side_of_plane(pts, t, tpi), 0);
  CHECK(!same_point(pts, lpi, tpi));
  CHECK(same_point(pts, tpi, tpi));
  // the approximation is close to the exact point
  double a[3];
  pts.approx(tpi, a);
  HP<Exact> tmp;
  const HP<Exact>& e = pts.exact(tpi, tmp);
  for (int k = 0; k < 3; ++k) {
    double x = exact_ratio_to_double(e.v[k], e.v[3]);
    CHECK(std::fabs(x - a[k]) <= 1e-15 * (1 + std::fabs(x)));
  }
  // orientation of implicit points in a face's projection: the LPI between two corners of a
  // triangle edge and a corner -> strictly oriented
  CHECK(orient2d_points(pts, 2, 0, lpi, 2) == -orient2d_points(pts, 2, lpi, 0, 2));
}

TEST(tritri_general_and_degenerate) {
  // a generic crossing pair
  Soup s = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0.2, 0.2, -1, 0.3, 0.25, 1, 0.6, 0.1, 0.5}}});
  TTResult r = tri_tri_csg(s, 0, 1);
  CHECK(r.kind == TTKind::Segment);
  // disjoint
  Soup d = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{5, 5, -1, 6, 5, 1, 5, 6, 0.5}}});
  CHECK(tri_tri_csg(d, 0, 1).kind == TTKind::None);
  // coplanar overlapping
  Soup c = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0.2, 0.2, 0, 1.2, 0.2, 0, 0.2, 1.2, 0}}});
  CHECK(tri_tri_csg(c, 0, 1).kind == TTKind::Coplanar);
  // coplanar disjoint
  Soup c2 = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{2, 2, 0, 3, 2, 0, 2, 3, 0}}});
  CHECK(tri_tri_csg(c2, 0, 1).kind == TTKind::None);
  // a vertex exactly on the other triangle (a point contact: no segment)
  Soup v = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0.25, 0.25, 0, 0.3, 0.2, 1, 0.2, 0.3, 1}}});
  CHECK(tri_tri_csg(v, 0, 1).kind == TTKind::Point);
  // a vertex exactly on the other triangle, the triangle crossing its plane there: a curve
  // through a vertex, still reported
  Soup vc = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0.25, 0.25, 0, 0.3, 0.2, 1, 0.2, 0.35, -1}}});
  CHECK(tri_tri_csg(vc, 0, 1).kind == TTKind::Degenerate);
  // sharing an edge position (different primitives), non-coplanar: touch along an edge
  Soup e = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0, 0, 0, 1, 0, 0, 0.3, 0, 1}}});
  CHECK(tri_tri_csg(e, 0, 1).kind == TTKind::Degenerate);
  // sharing a vertex position only (a point contact)
  Soup sv = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0, 0, 0, -1, 0, 1, 0, -1, 1}}});
  CHECK(tri_tri_csg(sv, 0, 1).kind == TTKind::Point);
  // vertex on the other plane but outside the triangle: no contact
  Soup vo = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{3, 3, 0, 3.3, 3.2, 1, 3.2, 3.3, 1}}});
  CHECK(tri_tri_csg(vo, 0, 1).kind == TTKind::None);
  // edge through the other triangle's edge (edge-edge)
  Soup ee = make_soup({{{0, 0, 0, 1, 0, 0, 0, 1, 0}}, {{0.5, -0.5, -1, 0.5, 0.5, 1, 2, 0, 0}}});
  TTResult rr = tri_tri_csg(ee, 0, 1);
  CHECK(rr.kind == TTKind::Degenerate);
}

TEST(validation_closed_tests) {
  double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0};
  double d[3] = {0.2, 0.2, 0}, e[3] = {0.3, 0.2, 1}, f[3] = {0.2, 0.3, 1};
  CHECK(tri_tri_intersect_closed(a, b, c, d, e, f));  // touching at a vertex counts
  double w1[3] = {0.3, 0.3, 0}, w2[3] = {0.4, 0.1, 0}, w3[3] = {0.5, -0.5, 0};
  CHECK(shared_edge_fold(a, b, w1, w2));   // same side: fold
  CHECK(!shared_edge_fold(a, b, w1, w3));  // opposite sides: flat
  double p[3] = {0.2, 0.2, -1}, q[3] = {0.2, 0.2, 1};
  CHECK(seg_tri_intersect_closed(p, q, a, b, c));
  double r[3] = {2, 2, -1}, s2[3] = {2, 2, 1};
  CHECK(!seg_tri_intersect_closed(r, s2, a, b, c));
  double on_edge_p[3] = {0.5, 0, -1}, on_edge_q[3] = {0.5, 0, 1};
  CHECK(seg_tri_intersect_closed(on_edge_p, on_edge_q, a, b, c));
}

TEST(expansion_exact_agrees_with_gmp) {
  // near-degenerate and exactly degenerate inputs at many scales: the expansion-arithmetic
  // exact stage must give the GMP sign every time
  uint64_t x = 88172645463325252ull;
  auto rnd = [&]() {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return static_cast<double>(x >> 11) / 9007199254740992.0;
  };
  int zeros = 0, n = 0;
  for (int it = 0; it < 20000; ++it) {
    double scale = std::ldexp(1.0, static_cast<int>(rnd() * 80) - 40);
    double a[3], b[3], c[3], d[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = (rnd() - 0.5) * scale;
      b[k] = (rnd() - 0.5) * scale;
      c[k] = (rnd() - 0.5) * scale;
    }
    // d on the plane (rounded), sometimes exactly (dyadic combination of small integers)
    double s = std::floor(rnd() * 8) / 8, t = std::floor(rnd() * 8) / 8;
    for (int k = 0; k < 3; ++k) d[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
    if (it % 3 == 0)
      for (int k = 0; k < 3; ++k) {  // integer grid: exact coplanarity is common
        a[k] = std::floor(a[k] / scale * 16);
        b[k] = std::floor(b[k] / scale * 16);
        c[k] = std::floor(c[k] / scale * 16);
        d[k] = a[k] + 2 * (b[k] - a[k]) - (c[k] - a[k]);
      }
    if (it % 7 == 0) d[it % 3] = bump(d[it % 3], (it % 5) - 2);
    int g = orient3d_gmp(a, b, c, d);
    CHECK_EQ(orient3d_exact(a, b, c, d), g);
    CHECK_EQ(orient3d(a, b, c, d), g);
    for (int k = 0; k < 3; ++k) {
      int g2 = orient2d_axis_gmp(k, a, b, d);
      CHECK_EQ(orient2d_axis_exact(k, a, b, d), g2);
      CHECK_EQ(orient2d_axis(k, a, b, d), g2);
    }
    zeros += g == 0;
    ++n;
  }
  std::printf("  %d of %d exactly coplanar\n", zeros, n);
  CHECK(zeros > 100);
}

TEST(orient3d_three_agrees_with_gmp_on_and_off_the_plane) {
  // random planes, tilted and axis-parallel, with points exactly on them (integer grids),
  // a few ulps off, and in general position: every sign as orient3d_gmp gives it
  Xorshift rng{0x9e3779b97f4a7c15ull};
  auto rnd = [&]() { return rng.uniform(); };
  int zeros = 0, n = 0;
  for (int it = 0; it < 3000; ++it) {
    double a[3], b[3], c[3], d[3][3];
    for (int k = 0; k < 3; ++k) {
      a[k] = std::floor(rnd() * 32) - 16;
      b[k] = std::floor(rnd() * 32) - 16;
      c[k] = std::floor(rnd() * 32) - 16;
    }
    if (it % 4 == 0) b[it % 3] = c[it % 3] = a[it % 3];  // a plane x_k = w
    if (it % 5 == 1)
      for (double* p : {a, b, c})
        for (int k = 0; k < 3; ++k) p[k] = p[k] * 0.1 + 1e-3;  // inexact coordinates
    for (int i = 0; i < 3; ++i) {
      const double s = std::floor(rnd() * 8) - 4, t = std::floor(rnd() * 8) - 4;
      for (int k = 0; k < 3; ++k) d[i][k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
      if ((it + i) % 3 == 1) d[i][(it + i) % 3] = bump(d[i][(it + i) % 3], ((it + i) % 5) - 2);
      if ((it + i) % 7 == 2)
        for (int k = 0; k < 3; ++k) d[i][k] = (rnd() - 0.5) * 40;
    }
    const double* dp[3] = {d[0], d[1], d[2]};
    int out[3];
    orient3d_three(a, b, c, dp, out);
    for (int i = 0; i < 3; ++i) {
      const int g = orient3d_gmp(a, b, c, d[i]);
      CHECK_EQ(out[i], g);
      zeros += g == 0;
      ++n;
    }
  }
  std::printf("  %d of %d on the plane\n", zeros, n);
  CHECK(zeros > 1000);
  CHECK(zeros < n - 1000);
}

TEST(coplanar_triangles_meet_as_closed_sets) {
  // triangles of one plane on a small grid (touching at vertices and along edges, nested,
  // apart): tri_tri_intersect_coplanar against a direct test of the closed sets -- some edge
  // pair meets, or a corner of one lies in the other
  Xorshift rng{0x2545f4914f6cdd1dull};
  auto grid = [&]() { return static_cast<double>(static_cast<int>((rng.next() >> 11) % 7)); };
  auto o2 = [](const double* p, const double* q, const double* r) { return orient2d_axis_gmp(2, p, q, r); };
  auto seg_meet = [&](const double* p, const double* q, const double* r, const double* s) {
    const int d1 = o2(r, s, p), d2 = o2(r, s, q), d3 = o2(p, q, r), d4 = o2(p, q, s);
    auto within = [](const double* x, const double* u, const double* v) {
      return std::min(u[0], v[0]) <= x[0] && x[0] <= std::max(u[0], v[0]) &&
             std::min(u[1], v[1]) <= x[1] && x[1] <= std::max(u[1], v[1]);
    };
    if (d1 * d2 < 0 && d3 * d4 < 0) return true;
    return (d1 == 0 && within(p, r, s)) || (d2 == 0 && within(q, r, s)) ||
           (d3 == 0 && within(r, p, q)) || (d4 == 0 && within(s, p, q));
  };
  auto inside = [&](const double* p, const double* const T[3]) {
    const int s = o2(T[0], T[1], T[2]);
    return o2(T[0], T[1], p) * s >= 0 && o2(T[1], T[2], p) * s >= 0 && o2(T[2], T[0], p) * s >= 0;
  };
  int meet = 0, n = 0;
  for (int it = 0; it < 4000; ++it) {
    double P[6][3];
    for (auto& p : P) p[0] = grid(), p[1] = grid(), p[2] = 0.5;
    const double* A[3] = {P[0], P[1], P[2]};
    const double* B[3] = {P[3], P[4], P[5]};
    if (o2(A[0], A[1], A[2]) == 0 || o2(B[0], B[1], B[2]) == 0) continue;
    bool ref = inside(A[0], B) || inside(B[0], A);
    for (int i = 0; i < 3 && !ref; ++i)
      for (int j = 0; j < 3 && !ref; ++j) ref = seg_meet(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3]);
    CHECK_EQ(tri_tri_intersect_coplanar(2, A[0], A[1], A[2], B[0], B[1], B[2]), ref);
    meet += ref;
    ++n;
  }
  std::printf("  %d of %d pairs meet\n", meet, n);
  CHECK(meet > 300);
  CHECK(meet < n - 300);
}

TEST(orient3d_ball_filter_is_right_on_the_whole_box_or_uncertain) {
  // boxes whose corners are exact doubles (a coarse grid), near planes through integer points
  // and on them: a decided sign must be orient3d_gmp's at all eight corners (det is affine in
  // the point, so the box's extremes are corners); and most boxes clear of the plane decide
  Xorshift rng{0x853c49e6748fea9bull};
  auto rnd = [&]() { return rng.uniform(); };
  int decided = 0, straddle = 0, n = 0;
  for (int it = 0; it < 4000; ++it) {
    double a[3], b[3], c[3], ctr[3], rad[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = std::floor(rnd() * 16) - 8;
      b[k] = std::floor(rnd() * 16) - 8;
      c[k] = std::floor(rnd() * 16) - 8;
    }
    const double s = std::floor(rnd() * 4) / 4, t = std::floor(rnd() * 4) / 4;
    const double scale = std::ldexp(1.0, -static_cast<int>(rnd() * 30));  // radii 2^-30 .. 1
    for (int k = 0; k < 3; ++k) {
      // on the plane (exactly: quarters of integer differences), then moved by a few radii
      ctr[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
      ctr[k] += std::floor(rnd() * 9 - 4) * scale;
      rad[k] = std::floor(rnd() * 3) * scale;
    }
    if (orient3d_gmp(a, b, c, a) != 0 || orient2d_axis_gmp(0, a, b, c) == 0 &&
        orient2d_axis_gmp(1, a, b, c) == 0 && orient2d_axis_gmp(2, a, b, c) == 0)
      continue;  // (a degenerate plane)
    const int f = orient3d_ball_filter(a, b, c, ctr, rad);
    int lo = 2, hi = -2;
    for (int m = 0; m < 8; ++m) {
      double x[3];
      for (int k = 0; k < 3; ++k) x[k] = ctr[k] + ((m >> k & 1) ? rad[k] : -rad[k]);  // exact
      const int g = orient3d_gmp(a, b, c, x);
      lo = std::min(lo, g);
      hi = std::max(hi, g);
    }
    if (f != kUncertain) {
      CHECK(lo == f && hi == f);
      ++decided;
    }
    straddle += lo != hi;
    ++n;
  }
  std::printf("  %d of %d decided, %d boxes straddle the plane\n", decided, n, straddle);
  CHECK(decided > n / 3);
  CHECK(straddle > n / 10);
}

int main() { return run_all_tests(); }
