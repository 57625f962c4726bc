// The exact constrained triangulation on hand-made inputs.
#include <cmath>
#include <set>

#include "implicit_point.hpp"
#include "mesh.hpp"
#include "tessellate.hpp"
#include "test_util.hpp"

using namespace ncsg;

namespace {

Soup points_soup(const std::vector<std::array<double, 3>>& P) {
  Soup s;
  s.n_prims = 1;
  for (auto& p : P) s.V.insert(s.V.end(), p.begin(), p.end());
  s.prim_vbegin = {0, static_cast<int32_t>(P.size())};
  s.prim_tbegin = {0, 0};
  s.names = {"pts"};
  s.inside_out = {0};
  return s;
}

double area2(const Soup& s, const SubTri& t) {
  const double *a = s.vp(t.v[0]), *b = s.vp(t.v[1]), *c = s.vp(t.v[2]);
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

void check_valid(const Soup& s, const PointTable& pts, const std::vector<SubTri>& T,
                 double total_area2, int orient_sign) {
  double sum = 0;
  for (size_t i = 0; i < T.size(); ++i) {
    CHECK_EQ(orient2d_points(pts, 2, T[i].v[0], T[i].v[1], T[i].v[2]), orient_sign);
    sum += area2(s, T[i]);
    for (int e = 0; e < 3; ++e) {
      int32_t n = T[i].nb[e];
      if (n < 0) {
        CHECK(is_boundary_tag(T[i].tag[e]));
        continue;
      }
      bool back = false;
      for (int f = 0; f < 3; ++f)
        if (T[n].nb[f] == static_cast<int32_t>(i) && T[n].v[f] == T[i].v[(e + 1) % 3] &&
            T[n].v[(f + 1) % 3] == T[i].v[e] && T[n].tag[f] == T[i].tag[e])
          back = true;
      CHECK(back);
    }
  }
  CHECK(std::fabs(sum - total_area2) < 1e-12 * std::fabs(total_area2));
}

bool has_edge(const std::vector<SubTri>& T, int32_t a, int32_t b, int32_t tag) {
  for (auto& t : T)
    for (int e = 0; e < 3; ++e)
      if (((t.v[e] == a && t.v[(e + 1) % 3] == b) || (t.v[e] == b && t.v[(e + 1) % 3] == a)) &&
          t.tag[e] == tag)
        return true;
  return false;
}

}  // namespace

TEST(triangle_with_interior_and_boundary_points) {
  Soup s = points_soup({{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {1, 1, 0}, {2, 0, 0}, {2, 2, 0},
                        {0.5, 2.5, 0}, {1, 2, 0}});
  PointTable pts(&s);
  TessInput in;
  in.axis = 2;
  in.corner[0] = 0; in.corner[1] = 1; in.corner[2] = 2;
  in.points = {3, 4, 5, 6, 7};
  in.cons = {{3, 7, 5}, {4, 7, 6}};  // the second crosses nothing; passes through (1,2)? no
  std::vector<SubTri> T;
  tessellate_face(pts, in, T);
  check_valid(s, pts, T, 16.0, 1);
  CHECK(has_edge(T, 3, 7, 5));
  CHECK(has_edge(T, 4, 7, 6));
}

TEST(clockwise_face_and_collinear_constraint_points) {
  // face given clockwise in the projection; a constraint passing exactly through a vertex
  Soup s = points_soup({{0, 0, 0}, {0, 6, 0}, {6, 0, 0}, {1, 1, 0}, {2, 2, 0}, {3, 3, 0},
                        {1, 3, 0}, {3, 1, 0}});
  PointTable pts(&s);
  TessInput in;
  in.axis = 2;
  in.corner[0] = 0; in.corner[1] = 1; in.corner[2] = 2;
  in.points = {3, 4, 5, 6, 7};
  in.cons = {{3, 5, 9}, {6, 7, 8}};  // 3-5 passes through 4; 6-7 crosses 3-5 at 4 exactly
  std::vector<SubTri> T;
  tessellate_face(pts, in, T);
  check_valid(s, pts, T, -36.0, -1);
  CHECK(has_edge(T, 3, 4, 9));
  CHECK(has_edge(T, 4, 5, 9));
  CHECK(has_edge(T, 6, 4, 8));
  CHECK(has_edge(T, 4, 7, 8));
}

TEST(crossing_constraints_are_reported) {
  Soup s = points_soup({{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0.5, 0.5, 0}, {2.5, 1.0, 0},
                        {0.6, 2.0, 0}, {2.0, 0.4, 0}});
  PointTable pts(&s);
  TessInput in;
  in.axis = 2;
  in.corner[0] = 0; in.corner[1] = 1; in.corner[2] = 2;
  in.points = {3, 4, 5, 6};
  in.cons = {{3, 4, 1}, {5, 6, 2}};
  std::vector<SubTri> T;
  CHECK_THROWS(tessellate_face(pts, in, T));
}

TEST(many_points_random) {
  std::vector<std::array<double, 3>> P{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  uint32_t r = 7;
  auto rnd = [&]() {
    r = r * 1664525u + 1013904223u;
    return (r >> 8) / double(1 << 24);
  };
  for (int i = 0; i < 400; ++i) {
    double x = rnd(), y = rnd();
    if (x + y >= 1) continue;
    P.push_back({x, y, 0});
  }
  for (int i = 0; i < 20; ++i) P.push_back({rnd(), 0, 0});  // boundary points
  Soup s = points_soup(P);
  PointTable pts(&s);
  TessInput in;
  in.axis = 2;
  in.corner[0] = 0; in.corner[1] = 1; in.corner[2] = 2;
  for (int32_t i = 3; i < static_cast<int32_t>(P.size()); ++i) in.points.push_back(i);
  // a chain of constraints through consecutive interior points (non-crossing: sorted by x on
  // a polyline is not guaranteed non-crossing, so use a star from one point to a few others)
  for (int i = 4; i < 40; i += 7) in.cons.push_back({3, i, i});
  std::vector<SubTri> T;
  tessellate_face(pts, in, T);
  check_valid(s, pts, T, 1.0, 1);
  for (int i = 4; i < 40; i += 7) {
    // the constraint may be split at collinear points (none expected with random points)
    CHECK(has_edge(T, 3, i, i));
  }
}

TEST(long_constraints_through_many_triangles) {
  // parallel chords y = k/64 from the leg x = 0 to the hypotenuse x + y = 1 (exact points),
  // through a cloud of random points: each chord crosses many edges (flips), and some
  // vertices end up with all their triangles crossed.
  std::vector<std::array<double, 3>> P{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  uint32_t r = 11;
  auto rnd = [&]() {
    r = r * 1664525u + 1013904223u;
    return (r >> 8) / double(1 << 24);
  };
  for (int i = 0; i < 600; ++i) {
    double x = rnd(), y = rnd();
    if (x + y >= 1) continue;
    P.push_back({x, y, 0});
  }
  std::vector<std::pair<int32_t, int32_t>> chords;
  for (int k = 3; k < 64; k += 4) {
    double y = k / 64.0;
    P.push_back({0, y, 0});
    P.push_back({1 - y, y, 0});
    chords.push_back({static_cast<int32_t>(P.size()) - 2, static_cast<int32_t>(P.size()) - 1});
  }
  Soup s = points_soup(P);
  PointTable pts(&s);
  TessInput in;
  in.axis = 2;
  in.corner[0] = 0; in.corner[1] = 1; in.corner[2] = 2;
  for (int32_t i = 3; i < static_cast<int32_t>(P.size()); ++i) in.points.push_back(i);
  for (size_t i = 0; i < chords.size(); ++i)
    in.cons.push_back({chords[i].first, chords[i].second, static_cast<int32_t>(i)});
  std::vector<SubTri> T;
  tessellate_face(pts, in, T);
  check_valid(s, pts, T, 1.0, 1);
  // every chord is a chain of constraint edges covering its length
  for (size_t i = 0; i < chords.size(); ++i) {
    double len = 0;
    for (auto& t : T)
      for (int e = 0; e < 3; ++e)
        if (t.tag[e] == static_cast<int32_t>(i)) len += std::fabs(s.vp(t.v[(e + 1) % 3])[0] - s.vp(t.v[e])[0]);
    double want = 2 * s.vp(chords[i].second)[0];  // each piece counted from both sides
    CHECK(std::fabs(len - want) < 1e-12);
  }
}

int main() { return run_all_tests(); }
