#include "general.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "classify.hpp"
#include "convex_kill.hpp"
#include "implicit_point.hpp"
#include "output.hpp"
#include "parallel.hpp"
#include "pipeline.hpp"
#include "predicates.hpp"
#include "tessellate.hpp"
#include "trim.hpp"
#include "tritri.hpp"

namespace ncsg {

namespace {

struct FSeg {
  int32_t face, p, q, cut;  // point ids, cutting plane id
};

// Three plane classes whose planes meet in one point only, sorted; none (-1) when a
// point's construction does not name them. Points with the same triple are the same point.
using PlaneTriple = std::array<int32_t, 3>;
constexpr PlaneTriple kNoTriple{-1, -1, -1};
// (hash maps keyed by three ids: looked up once per key and crossing, never iterated, so
// their order does not matter)
struct ThreeIdsHash {
  size_t operator()(const PlaneTriple& t) const { return mix(t[0], t[1], t[2]); }
  size_t operator()(const std::tuple<int32_t, int32_t, int32_t>& t) const {
    return mix(std::get<0>(t), std::get<1>(t), std::get<2>(t));
  }
  static size_t mix(int32_t a, int32_t b, int32_t c) {
    uint64_t h = (uint64_t(uint32_t(a)) * 0x9E3779B97F4A7C15ull) ^ uint64_t(uint32_t(b));
    h = (h * 0xC2B2AE3D27D4EB4Full) ^ uint64_t(uint32_t(c));
    h ^= h >> 29;
    h *= 0x165667B19E3779F9ull;
    return static_cast<size_t>(h ^ (h >> 32));
  }
};

// The plane triples of the implicit points, from their constructions, without arithmetic
// (CAD scenes build one point many ways: an edge of one cube's cap crossing another's side
// is also the crossing, on a third cube's coplanar cap, of two cuts; exact equality tests of
// such copies were most of the general path's point phase). Lines are named by two plane
// classes: an edge of exactly two faces whose classes differ (soup.plane_id joins coplanar
// neighbours, so such faces are not coplanar) is the line of their planes.
class PointPlanes {
 public:
  PointPlanes(const Soup& soup, const std::vector<int32_t>& pclass) : soup_(soup), pclass_(pclass) {
    const int32_t nv = soup.n_verts(), nt = soup.n_tris();
    vt_begin_.assign(nv + 1, 0);
    for (int32_t v : soup.T) ++vt_begin_[v + 1];
    for (int32_t v = 0; v < nv; ++v) vt_begin_[v + 1] += vt_begin_[v];
    vt_slot_.resize(soup.T.size());
    std::vector<int32_t> fill(vt_begin_.begin(), vt_begin_.end() - 1);
    for (int32_t s = 0; s < 3 * nt; ++s) vt_slot_[fill[soup.T[s]]++] = s;
  }
  // an extra plane of the point table (id >= n_tris) through the edge (c, d)
  void add_extra_plane(int32_t id, int32_t c, int32_t d) {
    const size_t i = static_cast<size_t>(id - soup_.n_tris());
    if (extra_edge_.size() <= i) extra_edge_.resize(i + 1, {-1, -1});
    extra_edge_[i] = {c, d};
  }
  // The line of edge (u, v) as two plane classes (its faces', see across), or false.
  bool edge_line(int32_t u, int32_t v, int32_t out[2]) const {
    for (int32_t i = vt_begin_[u]; i < vt_begin_[u + 1]; ++i) {
      const int32_t t = vt_slot_[i] / 3, j = vt_slot_[i] % 3;
      // edge j of t runs u -> v; edge j + 2 runs v -> u
      const int e = soup_.T[3 * t + (j + 1) % 3] == v ? j : (soup_.T[3 * t + (j + 2) % 3] == v ? (j + 2) % 3 : -1);
      if (e < 0) continue;
      out[0] = pclass_[t];
      out[1] = across(t, e);
      return out[1] >= 0;
    }
    return false;
  }
  // The line where plane `cut` (a triangle, or an extra plane through an edge of a triangle
  // coplanar with the face) cuts the plane of class `fc`: the class other than fc, or -1.
  int32_t cut_line(int32_t fc, int32_t cut) const {
    if (cut < soup_.n_tris()) return pclass_[cut] == fc ? -1 : pclass_[cut];
    const size_t x = static_cast<size_t>(cut - soup_.n_tris());
    if (x >= extra_edge_.size() || extra_edge_[x][0] < 0) return -1;
    const auto& e = extra_edge_[x];
    int32_t l[2];
    if (!edge_line(e[0], e[1], l)) return -1;
    return l[0] == fc ? l[1] : (l[1] == fc ? l[0] : -1);
  }
  // A point of the lines (fc, x) and (fc, y) in the plane of class fc (they cross there once)
  static PlaneTriple crossing(int32_t fc, int32_t x, int32_t y) {
    if (x < 0 || y < 0 || x == y) return kNoTriple;
    PlaneTriple r{fc, x, y};
    std::sort(r.begin(), r.end());
    return r;
  }
  // An LPI point of the table: edge (a, b) with a triangle's plane (a well-defined crossing,
  // so that plane does not hold the edge's line), or with the extra plane through a coplanar
  // edge (c, d) (the crossing of the two edges: in the plane of a class both edges lie on).
  PlaneTriple lpi(const PointKey& k) const {
    int32_t e[2];
    if (!edge_line(k.a, k.b, e)) return kNoTriple;
    if (k.c < soup_.n_tris()) {
      const int32_t c = pclass_[k.c];
      if (c == e[0] || c == e[1]) return kNoTriple;
      PlaneTriple r{e[0], e[1], c};
      std::sort(r.begin(), r.end());
      return r;
    }
    const size_t x = static_cast<size_t>(k.c - soup_.n_tris());
    if (x >= extra_edge_.size() || extra_edge_[x][0] < 0) return kNoTriple;
    const auto& cd = extra_edge_[x];
    int32_t g[2];
    if (!edge_line(cd[0], cd[1], g)) return kNoTriple;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        if (e[i] == g[j]) return crossing(e[i], e[1 - i], g[1 - j]);
    return kNoTriple;
  }

  // The plane classes an implicit point without a triple lies on, by its construction, to
  // `f`: an LPI on its plane and on those of the triangles around its edge (an edge inside a
  // flat patch names no line, but lies in that patch's plane: CAD cubes' diagonals), a TPI
  // on its three planes (its key names them).
  template <class F>
  void key_planes(const PointKey& k, F&& f) const {
    auto plane_class = [&](int32_t pl) { return pl < soup_.n_tris() ? pclass_[pl] : pl; };
    if (k.kind == static_cast<uint8_t>(PKind::TPI)) {
      for (int32_t pl : {k.a, k.b, k.c}) f(plane_class(pl));
      return;
    }
    f(plane_class(k.c));
    edge_faces(k.a, k.b, [&](int32_t t) { f(pclass_[t]); });
  }
  // The triangles with the edge (u, v), to f
  template <class F>
  void edge_faces(int32_t u, int32_t v, F&& f) const {
    for (int32_t i = vt_begin_[u]; i < vt_begin_[u + 1]; ++i) {
      const int32_t t = vt_slot_[i] / 3, j = vt_slot_[i] % 3;
      if (soup_.T[3 * t + (j + 1) % 3] == v || soup_.T[3 * t + (j + 2) % 3] == v) f(t);
    }
  }
  // Per point, the plane classes it lies on by construction (CSR over the canonical ids
  // `canon`, which must outlive the queries): an input vertex on the planes of its
  // triangles, an implicit point on those of its triple (else key_planes), and a point on
  // those of every point merged into it.
  void index_points(const PointTable& pts, const std::vector<int32_t>& canon,
                    const std::vector<PlaneTriple>& triple) {
    canon_ = &canon;
    const int32_t n = static_cast<int32_t>(canon.size()), n_input = pts.n_input();
    // (counted, filled, then each point's few classes sorted: a global sort of the pairs
    // cost as much as the merging it serves)
    std::vector<int32_t> cnt(n + 1, 0);
    for (int32_t v = 0; v < n_input; ++v) cnt[canon[v] + 1] += vt_begin_[v + 1] - vt_begin_[v];
    for (size_t i = 0; i < triple.size(); ++i) {
      int32_t& c = cnt[canon[n_input + i] + 1];
      if (triple[i][0] >= 0) c += 3;
      else key_planes(pts.key(n_input + static_cast<int32_t>(i)), [&](int32_t) { ++c; });
    }
    for (int32_t i = 0; i < n; ++i) cnt[i + 1] += cnt[i];
    std::vector<int32_t> all(cnt[n]);
    std::vector<int32_t> fill(cnt.begin(), cnt.end() - 1);
    for (int32_t v = 0; v < n_input; ++v)
      for (int32_t i = vt_begin_[v]; i < vt_begin_[v + 1]; ++i)
        all[fill[canon[v]]++] = pclass_[vt_slot_[i] / 3];
    for (size_t i = 0; i < triple.size(); ++i) {
      int32_t& at = fill[canon[n_input + i]];
      if (triple[i][0] >= 0)
        for (int32_t c : triple[i]) all[at++] = c;
      else
        key_planes(pts.key(n_input + static_cast<int32_t>(i)), [&](int32_t c) { all[at++] = c; });
    }
    tri_begin_.assign(n + 1, 0);
    for (size_t i = 0; i < triple.size(); ++i)
      if (triple[i][0] >= 0) ++tri_begin_[canon[n_input + i] + 1];
    for (int32_t i = 0; i < n; ++i) tri_begin_[i + 1] += tri_begin_[i];
    tri_of_.resize(tri_begin_[n]);
    {
      std::vector<int32_t> at(tri_begin_.begin(), tri_begin_.end() - 1);
      for (size_t i = 0; i < triple.size(); ++i)
        if (triple[i][0] >= 0) tri_of_[at[canon[n_input + i]]++] = triple[i];
    }
    on_begin_.assign(n + 1, 0);
    on_plane_.clear();
    on_plane_.reserve(all.size());
    for (int32_t p = 0; p < n; ++p) {
      auto b = all.begin() + cnt[p], e = all.begin() + cnt[p + 1];
      std::sort(b, e);
      on_plane_.insert(on_plane_.end(), b, std::unique(b, e));
      on_begin_[p + 1] = static_cast<int32_t>(on_plane_.size());
    }
  }
  // The plane classes point p lies on by construction, sorted: [first, second)
  std::pair<const int32_t*, const int32_t*> planes_of(int32_t p) const {
    if (p + 1 >= static_cast<int32_t>(on_begin_.size())) return {nullptr, nullptr};
    p = (*canon_)[p];
    return {on_plane_.data() + on_begin_[p], on_plane_.data() + on_begin_[p + 1]};
  }
  // Point p lies on the plane of class c, by construction (false: not known)
  bool on_plane(int32_t p, int32_t c) const {
    if (c < 0 || p + 1 >= static_cast<int32_t>(on_begin_.size())) return false;
    p = (*canon_)[p];
    return std::binary_search(on_plane_.begin() + on_begin_[p], on_plane_.begin() + on_begin_[p + 1], c);
  }
  // The plane class across edge e of triangle t (the edge's line is where that plane meets
  // t's), or -1: not a manifold edge, or the face across is coplanar
  int32_t across(int32_t t, int e) const {
    const int32_t s = 3 * t + e, a = soup_.adj[s];
    if (a < 0 || soup_.fan_next[s] != a || soup_.fan_next[a] != s) return -1;
    const int32_t c = pclass_[a / 3];
    return c == pclass_[t] ? -1 : c;
  }
  // Two plane classes whose planes hold the points p and q and meet in a line (they are two
  // of one point's triple, so not one plane): that line is p-q. False: none known.
  bool common_line(int32_t p, int32_t q, int32_t out[2]) const {
    for (int side = 0; side < 2; ++side) {
      const int32_t a = (*canon_)[side ? q : p], b = side ? p : q;
      for (int32_t t = tri_begin_[a]; t < tri_begin_[a + 1]; ++t)
        for (int i = 0; i < 3; ++i)
          for (int j = i + 1; j < 3; ++j)
            if (on_plane(b, tri_of_[t][i]) && on_plane(b, tri_of_[t][j])) {
              out[0] = tri_of_[t][i];
              out[1] = tri_of_[t][j];
              return true;
            }
    }
    return false;
  }

 private:
  const Soup& soup_;
  const std::vector<int32_t>& pclass_;
  std::vector<int32_t> vt_begin_, vt_slot_;  // CSR: per vertex, its half-edges 3t + j
  const std::vector<int32_t>* canon_ = nullptr;  // index_points: the caller's, kept current
  std::vector<int32_t> on_begin_, on_plane_, tri_begin_;
  std::vector<PlaneTriple> tri_of_;  // CSR (tri_begin_): the triples of each canonical point
  std::vector<std::array<int32_t, 2>> extra_edge_;
};

// Collinearity in a face from the plane classes: points of the face's plane that all lie on
// the plane of one other class lie on the line where it cuts the face's (checked to be another
// plane: two classes hold one plane where its triangles never met).
class PlaneCollinear final : public CollinearTest {
 public:
  PlaneCollinear(const PointTable& pts, const PointPlanes& planes, const std::vector<int32_t>& pclass)
      : pts_(pts), planes_(planes), pclass_(pclass) {}
  bool collinear(int32_t face, int32_t p, int32_t q, int32_t r) const override {
    if (face < 0) return false;
    const int32_t fc = pclass_[face];
    auto [b, e] = planes_.planes_of(p);
    for (; b != e; ++b)
      if (*b != fc && planes_.on_plane(q, *b) && planes_.on_plane(r, *b) && !face_plane(face, *b))
        return true;
    return false;
  }

 private:
  bool face_plane(int32_t face, int32_t plane) const {
    const double *f[3], *g[3];
    pts_.plane_points(face, f);
    pts_.plane_points(plane, g);
    for (const double* x : g)
      if (orient3d(f[0], f[1], f[2], x) != 0) return false;
    return true;
  }
  const PointTable& pts_;
  const PointPlanes& planes_;
  const std::vector<int32_t>& pclass_;
};

// Exact point identity: canon[id] = the smallest id with exactly the same coordinates, kept
// in `parent` (a union-find over all points) across calls; the points from `index.box.size()`
// (those of earlier calls) to the table's end are new. The candidates of each new implicit
// point come from BVHs over the boxes (equal points have overlapping boxes; a sweep along x is
// quadratic in the points of one plane x = c, which CAD scenes are made of): one per call, kept
// in `index` for the later calls. Input vertices (the first call's first points) are equal
// where their doubles are: a sort. The classes, hence canon, do not depend on the order the
// pairs are met in.
struct PointMergeIndex {
  std::vector<Box> box;  // per point indexed so far
  std::vector<Bvh> bvh;  // per call, over its new points
};
std::vector<int32_t> merge_equal_points(const PointTable& pts, std::vector<int32_t>& parent,
                                        PointMergeIndex& index, int64_t& merged, int threads) {
  const int32_t n = pts.size(), from = static_cast<int32_t>(index.box.size());
  parent.resize(n);
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<Box>& box = index.box;
  box.resize(n);
  for (int32_t i = from; i < n; ++i) box[i] = pts.box_any(i);
  index.bvh.emplace_back();
  index.bvh.back().build(box, from, n, threads);
  // Per new point a: the smallest earlier point equal to it, or -1.
  std::vector<int32_t> earlier(static_cast<size_t>(n - from), -1);
  // (input vertices: by their coordinates, sorted; the smallest of a run is every other's)
  const int32_t inputs_end = std::max(from, std::min(n, pts.n_input()));
  if (inputs_end > from) {
    std::vector<int32_t> order(inputs_end - from);
    for (int32_t v = from; v < inputs_end; ++v) order[v - from] = v;
    auto coords = [&](int32_t v) {
      const double* x = pts.xyz(v);
      return std::make_tuple(x[0], x[1], x[2]);
    };
    parallel_sort(order, threads, [&](int32_t x, int32_t y) {
      const auto cx = coords(x), cy = coords(y);
      return cx < cy || (!(cy < cx) && x < y);
    });
    for (size_t i = 1, first = 0; i < order.size(); ++i) {
      if (coords(order[i]) != coords(order[first])) first = i;
      else earlier[order[i] - from] = order[first];
    }
  }
  // (the others: their candidates are tried in increasing order and the first equal one ends
  // the search, so a point of a class of k copies mostly costs one exact test. Pairs of old
  // points were settled by an earlier call. Equality is transitive: joining a to that
  // point's class, in increasing a, gives every class with its smallest point as root.)
  parallel_for(n - inputs_end, threads, [&](int64_t i) {
    const int32_t a = inputs_end + static_cast<int32_t>(i);
    std::vector<int32_t> cand;
    for (const Bvh& t : index.bvh)
      t.query_box(box[a], [&](int32_t b) {
        if (b < a && box[a].overlaps(box[b])) cand.push_back(b);
      });
    std::sort(cand.begin(), cand.end());
    for (int32_t b : cand)
      if (same_point(pts, a, b)) {
        earlier[a - from] = b;
        return;
      }
  }, 256);
  for (int32_t a = from; a < n; ++a) {
    const int32_t b = earlier[a - from];
    parent[a] = b < 0 ? a : find(b);
  }
  std::vector<int32_t> canon(n);
  merged = 0;
  for (int32_t i = 0; i < n; ++i) {
    canon[i] = find(i);
    merged += canon[i] != i;
  }
  return canon;
}

// p, a point of triangle t's plane, lies on the line of t's edge e by construction: a
// corner, the crossing of that edge with a plane, or a point on the plane across the edge
// (PointPlanes: the edge's line is where that plane meets t's)
bool on_edge_by_construction(const PointTable& pts, const PointPlanes& planes, int32_t t, int e,
                             int32_t p) {
  const int32_t* c = pts.soup().tv(t);
  int32_t u = c[e], v = c[(e + 1) % 3];
  if (p == u || p == v) return true;
  if (!pts.is_input(p)) {
    const PointKey& key = pts.key(p);
    if (key.kind == static_cast<uint8_t>(PKind::LPI) && key.a == std::min(u, v) &&
        key.b == std::max(u, v))
      return true;
  }
  return planes.on_plane(p, planes.across(t, e));
}
// p (a point of t's plane) lies on the line of t's edge e, in projection k: by construction,
// else by an exact orient2d
bool on_face_edge(const PointTable& pts, const PointPlanes& planes, int k, int32_t t, int e,
                  int32_t p) {
  const int32_t* c = pts.soup().tv(t);
  return on_edge_by_construction(pts, planes, t, e, p) ||
         orient2d_points(pts, k, c[e], c[(e + 1) % 3], p) == 0;
}
// orient2d of edge e of triangle t and p (a point of t's plane), 0 without arithmetic when p
// lies on that edge by construction (an exact zero is the expensive case of orient2d)
int orient_to_edge(const PointTable& pts, const PointPlanes& planes, int k, int32_t t, int e,
                   int32_t p) {
  if (on_edge_by_construction(pts, planes, t, e, p)) return 0;
  const int32_t* c = pts.soup().tv(t);
  return orient2d_points(pts, k, c[e], c[(e + 1) % 3], p);
}

// An axis other than `skip` along which the distinct points a and b differ, with
// dir = compare_coord(a, b) there; -1 if none. An axis where their certified boxes are apart
// is taken first: along an axis-parallel line the other coordinates are equal, and
// comparing them costs an exact zero.
int axis_apart(const PointTable& pts, int skip, int32_t a, int32_t b, int& dir) {
  const Box ba = pts.box_any(a), bb = pts.box_any(b);
  for (int j = 0; j < 3; ++j) {
    if (j == skip) continue;
    dir = ba.hi[j] < bb.lo[j] ? -1 : (bb.hi[j] < ba.lo[j] ? 1 : 0);
    if (dir != 0) return j;
  }
  for (int j = 0; j < 3; ++j)
    if (j != skip && (dir = compare_coord(pts, j, a, b)) != 0) return j;
  return -1;
}

// x and y lie on opposite sides of s along some axis, by their certified boxes (a filter:
// false says nothing)
bool opposite_sides(const PointTable& pts, int32_t s, int32_t x, int32_t y) {
  const Box bs = pts.box_any(s), bx = pts.box_any(x), by = pts.box_any(y);
  for (int j = 0; j < 3; ++j)
    if ((bx.hi[j] < bs.lo[j] && bs.hi[j] < by.lo[j]) || (by.hi[j] < bs.lo[j] && bs.hi[j] < bx.lo[j]))
      return true;
  return false;
}

// r, a point of the line p-q, lies strictly between p and q (exact)
bool between_on_line(const PointTable& pts, int32_t p, int32_t q, int32_t r) {
  int s = 0;
  const int k = axis_apart(pts, -1, p, q, s);
  return k >= 0 && compare_coord(pts, k, p, r) == s && compare_coord(pts, k, r, q) == s;
}
// r lies strictly inside the segment p-q (3D, exact). The projections are tried from axis
// `first` (the dominant axis of p-q's face): there a point off the line is told by one
// nonzero orient2d, where in a projection along the face's plane (an axis-parallel face
// seen edge-on) every point of the face gives an exact zero, the expensive case.
bool inside_segment(const PointTable& pts, int32_t p, int32_t q, int32_t r, int first) {
  for (int j = 0; j < 3; ++j)
    if (orient2d_points(pts, (first + j) % 3, p, q, r) != 0) return false;
  return between_on_line(pts, p, q, r);
}

// Whether edge (u, w) of triangle y is inside a flat patch of y's surface: the edge is
// manifold (exactly two faces) and the face across it is exactly coplanar with y and lies on
// the other side of the edge (so both have the same orientation: no fold). A coplanar piece
// of such an edge on another primitive's face f separates two parts of f that are both on
// y's coplanar surface, with the same orientation and the same winding number of y's
// primitive around them: no label differs across it, so it is not a constraint (the points
// the output needs there are restored by the T-junction split). A self-intersecting
// primitive (flags) keeps every piece: its coincident faces are told apart by triangle ids.
bool inside_flat_patch(const Soup& soup, int32_t y, int32_t u, int32_t w,
                       const std::vector<uint8_t>* winding) {
  if (winding && (*winding)[soup.tri_prim[y]]) return false;
  const int32_t* v = soup.tv(y);
  int j = 0;
  while (j < 3 && !((v[j] == u && v[(j + 1) % 3] == w) || (v[j] == w && v[(j + 1) % 3] == u))) ++j;
  if (j == 3) return false;
  int32_t s = 3 * y + j, a = soup.adj[s];
  if (a < 0 || soup.fan_next[s] != a || soup.fan_next[a] != s) return false;
  int32_t y2 = a / 3;
  const double *p0 = soup.vp(v[0]), *p1 = soup.vp(v[1]), *p2 = soup.vp(v[2]);
  const double* far = soup.vp(soup.T[3 * y2 + (a % 3 + 2) % 3]);
  if (orient3d(p0, p1, p2, far) != 0) return false;
  int k = dominant_axis(p0, p1, p2);
  const double *e0 = soup.vp(v[j]), *e1 = soup.vp(v[(j + 1) % 3]), *own = soup.vp(v[(j + 2) % 3]);
  return orient2d_axis(k, e0, e1, own) * orient2d_axis(k, e0, e1, far) < 0;
}

// Whether a piece on face f along the edge u-w of triangle y (of another clean primitive Q;
// u, w on f's plane) separates nothing f's decision depends on. Q's surface near the open
// edge is y and the triangle across it (a manifold edge): when each of them is coplanar with
// f or on one side s of f's plane (the same for both, not both coplanar: that is a flat
// patch), the other side's half-space near the piece holds none of Q's surface, so crossing
// the piece changes Q's membership on side s only. Where P's own membership on side s (in
// front: outside, behind: inside, whether P is inside-out or not) fixes nodes over every leaf
// of Q (`forced`, per primitive and side: CsgTree::fixed_nodes), the tree's value there does
// not depend on Q, so neither does P's decision. A group then holds both sides of the piece:
// classify.cpp gives the labels the tree ignores one value over the group (canonical_labels),
// so labels from samples on either side, or carried to it, agree. When one of the two is
// coplanar, the piece also bounds the part of f that coincides with Q's face: that part is
// f's to output (classify keeps the lowest copy) only if Q comes after P, and then nothing
// is separated. A piece along an edge of f marks a barrier (classify carries no label across
// it) and is kept.
bool one_sided_piece(const Soup& soup, const CsgTree& tree,
                     const std::vector<std::vector<int32_t>>& forced,
                     int32_t f, int32_t y, int32_t u, int32_t w,
                     const std::vector<uint8_t>* winding) {
  const int32_t P = soup.tri_prim[f], Q = soup.tri_prim[y];
  if (P == Q || (winding && ((*winding)[P] || (*winding)[Q]))) return false;
  const int32_t* v = soup.tv(y);
  int j = 0;
  while (j < 3 && !((v[j] == u && v[(j + 1) % 3] == w) || (v[j] == w && v[(j + 1) % 3] == u))) ++j;
  if (j == 3) return false;
  const int32_t e = 3 * y + j, a = soup.adj[e];
  if (a < 0 || soup.fan_next[e] != a || soup.fan_next[a] != e) return false;
  const int32_t* fv = soup.tv(f);
  const double *f0 = soup.vp(fv[0]), *f1 = soup.vp(fv[1]), *f2 = soup.vp(fv[2]);
  const int s1 = orient3d(f0, f1, f2, soup.vp(v[(j + 2) % 3]));
  const int s2 = orient3d(f0, f1, f2, soup.vp(soup.T[3 * (a / 3) + (a % 3 + 2) % 3]));
  if (s1 * s2 < 0 || (s1 == 0 && s2 == 0)) return false;
  if ((s1 == 0 || s2 == 0) && Q < P) return false;
  const int side = s1 != 0 ? s1 : s2;
  if (!tree.leaves_under_any(Q, forced[2 * static_cast<size_t>(P) + (side < 0)])) return false;
  const int k = dominant_axis(f0, f1, f2);
  const double *pu = soup.vp(u), *pw = soup.vp(w);
  for (int i = 0; i < 3; ++i) {
    const double *a0 = soup.vp(fv[i]), *a1 = soup.vp(fv[(i + 1) % 3]);
    if (orient2d_axis(k, a0, a1, pu) == 0 && orient2d_axis(k, a0, a1, pw) == 0) return false;
  }
  return true;
}

// A box holding the segment p-q (certified boxes of its ends).
Box segment_box(const PointTable& pts, int32_t p, int32_t q) {
  Box b = pts.box_any(p);
  b.add(pts.box_any(q));
  return b;
}

// The points on piece a-b (ends and crossings, `mid`: the crossings, any order) in order from
// a to b: by the coordinate along which a and b differ, exact (all lie on the piece's line, so
// distinct points differ there). Returned in `mid`, a first, b last.
void order_along(const PointTable& pts, int k, int32_t a, int32_t b, std::vector<int32_t>& mid) {
  int dir = 0;
  const int axis = axis_apart(pts, k, a, b, dir);
  if (axis < 0) throw InternalError("general path: a piece whose ends coincide in projection");
  mid.push_back(a);
  mid.push_back(b);
  std::sort(mid.begin(), mid.end());
  mid.erase(std::unique(mid.begin(), mid.end()), mid.end());
  std::sort(mid.begin(), mid.end(),
            [&](int32_t x, int32_t y) { return x != y && compare_coord(pts, axis, x, y) == dir; });
}

// Whether a part u-v of a piece on face f lies inside a face g of a primitive before f's,
// exactly coplanar with f: f is discarded on both sides of it there (of coincident copies only
// the lowest triangle's is output, classify.cpp), so it separates nothing that is output and
// is not a constraint. u and v in the closed triangle g and not both on one of its edge lines:
// the open part is in g's interior (g is convex). Containment is cached per (point, g).
class CoverTest {
 public:
  CoverTest(const Soup& soup, const PointTable& pts, const PointPlanes& planes, int k,
            const int32_t* lower, int32_t n)
      : soup_(soup), pts_(pts), planes_(planes), k_(k), lower_(lower, lower + n) {
    for (int32_t g : lower_) {
      const int32_t* v = soup.tv(g);
      Box b = Box::empty();
      for (int e = 0; e < 3; ++e) b.add(soup.vp(v[e]));
      box_.push_back(b);
      sign_.push_back(orient2d_axis(k, soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2])));
    }
  }
  bool covered_part(int32_t u, int32_t v) {
    // (a lower triangle whose box misses the box of either end is skipped before the cache: a
    // cap coplanar with a hundred others has that many lower triangles for every piece)
    const Box ub = pts_.box_any(u), vb = pts_.box_any(v);
    size_t cu = 0, cv = 0;
    bool cached = false;
    for (size_t i = 0; i < lower_.size(); ++i) {
      if (!ub.overlaps(box_[i]) || !vb.overlaps(box_[i])) continue;
      if (!cached) {
        cu = cache(u);
        cv = cache(v);
        cached = true;
      }
      int mu = in_closed(u, cu, i);
      if (mu < 0) continue;
      int mv = in_closed(v, cv, i);
      if (mv >= 0 && (mu & mv) == 0) return true;
    }
    return false;
  }

 private:
  static constexpr int8_t kUnknown = -2;
  // the offset of p's results (one per lower triangle) in pool_
  size_t cache(int32_t p) {
    auto [it, added] = cache_.try_emplace(p, pool_.size());
    if (added) pool_.resize(pool_.size() + lower_.size(), kUnknown);
    return it->second;
  }
  // -1: p outside g = lower_[i]; else the bit mask of g's edge lines p lies on
  int in_closed(int32_t p, size_t cp, size_t i) {
    int8_t& m = pool_[cp + i];
    if (m != kUnknown) return m;
    m = -1;  // (covered_part asks only where p's box meets g's)
    int mask = 0;
    for (int e = 0; e < 3; ++e) {
      // (p lies in the face's plane, which is g's)
      int o = orient_to_edge(pts_, planes_, k_, lower_[i], e, p) * sign_[i];
      if (o < 0) return m;
      if (o == 0) mask |= 1 << e;
    }
    return m = static_cast<int8_t>(mask);
  }
  const Soup& soup_;
  const PointTable& pts_;
  const PointPlanes& planes_;
  int k_;
  std::vector<int32_t> lower_;
  std::vector<Box> box_;
  std::vector<int> sign_;
  std::unordered_map<int32_t, size_t> cache_;  // point -> offset in pool_
  std::vector<int8_t> pool_;
};

// The tags of a face's constraints (tag: the index of its piece in `ss`, in; a tessellation
// tag, out): a simple tag where exactly one piece lies there, cut by a triangle g of
// another primitive q whose interior it crosses (not along an edge line of g), and no
// other constraint overlaps it on its line: near it only g's plane crosses the face, so
// moving across it changes q's winding number by one and nothing else (classify.cpp carries
// labels across it). The tag is kGeneralSimpleTag + q for a clean q (its membership
// toggles), kGeneralSimpleTag + n_prims + g for a self-intersecting one (the step's sign is
// the side of g's plane entered). 0 elsewhere. `f`: the face.
void simple_tags(const Soup& soup, const PointTable& pts, const PointPlanes& planes, int k, int32_t f,
                 const std::vector<FSeg>& ss, const std::vector<int32_t>& pclass,
                 const std::vector<uint8_t>* winding, std::vector<TessInput::Con>& cons) {
  const int32_t nt = soup.n_tris(), P = soup.tri_prim[f];
  const int32_t* fv = soup.tv(f);
  std::sort(cons.begin(), cons.end(), [](const TessInput::Con& x, const TessInput::Con& y) {
    return std::tie(x.a, x.b, x.tag) < std::tie(y.a, y.b, y.tag);
  });
  std::vector<TessInput::Con> uc;
  std::vector<int32_t> prim;  // per unique constraint: its simple tag's offset so far, else -1
  std::vector<int32_t> line;  // per unique constraint: its line (the plane class of a cut)
  for (size_t i = 0; i < cons.size();) {
    size_t j = i;
    while (j < cons.size() && cons[j].a == cons[i].a && cons[j].b == cons[i].b) ++j;
    const int32_t a = cons[i].a, b = cons[i].b, g = ss[cons[i].tag].cut;
    int32_t q = -1;
    if (j - i == 1 && g < nt && soup.tri_prim[g] != P) {
      const int32_t* v = soup.tv(g);
      const int kg = dominant_axis(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]));
      // (a and b lie on g's plane: the piece is cut out of the face by it. It lies along an
      // edge of g only if that edge lies in f's plane, both its ends: asked first, of input
      // points, where most pieces cross g and the ends' orient2d is the expensive test)
      int in_f = 0;  // bit e: g's corner e on f's plane (by its plane classes, else exactly)
      for (int e = 0; e < 3; ++e)
        if (planes.on_plane(v[e], pclass[f]) ||
            orient3d(soup.vp(fv[0]), soup.vp(fv[1]), soup.vp(fv[2]), soup.vp(v[e])) == 0)
          in_f |= 1 << e;
      bool on_edge = false;
      for (int e = 0; e < 3 && !on_edge; ++e)
        on_edge = (in_f >> e & 1) && (in_f >> (e + 1) % 3 & 1) &&
                  on_face_edge(pts, planes, kg, g, e, a) && on_face_edge(pts, planes, kg, g, e, b);
      const int32_t Q = soup.tri_prim[g];
      if (!on_edge) q = winding && (*winding)[Q] ? soup.n_prims + g : Q;
    }
    uc.push_back({a, b, 0});
    prim.push_back(q);
    line.push_back(g < nt ? pclass[g] : g);
    i = j;
  }
  // collinear constraints overlapping in more than a point: neither is simple
  // (the pairs whose boxes meet, by a sweep along the axis the boxes spread most on: one face
  // of a CAD plate holds the cuts of a hundred holes. Which pair comes first does not matter:
  // a pair only ever clears both of its tags)
  std::vector<Box> bx(uc.size());
  Box all = Box::empty();
  for (size_t i = 0; i < uc.size(); ++i) {
    bx[i] = segment_box(pts, uc[i].a, uc[i].b);
    all.add(bx[i]);
  }
  int sweep = 0;
  for (int ax = 1; ax < 3; ++ax)
    if (all.hi[ax] - all.lo[ax] > all.hi[sweep] - all.lo[sweep]) sweep = ax;
  std::vector<int32_t> by_lo(uc.size());
  for (size_t i = 0; i < uc.size(); ++i) by_lo[i] = static_cast<int32_t>(i);
  std::sort(by_lo.begin(), by_lo.end(), [&](int32_t x, int32_t y) {
    return std::make_pair(bx[x].lo[sweep], x) < std::make_pair(bx[y].lo[sweep], y);
  });
  for (size_t x = 0; x < by_lo.size(); ++x)
    for (size_t y = x + 1; y < by_lo.size() && bx[by_lo[y]].lo[sweep] <= bx[by_lo[x]].hi[sweep]; ++y) {
      const size_t i = std::min(by_lo[x], by_lo[y]), j = std::max(by_lo[x], by_lo[y]);
      if ((prim[i] < 0 && prim[j] < 0) || !bx[i].overlaps(bx[j])) continue;
      const int32_t a = uc[i].a, b = uc[i].b, c = uc[j].a, d = uc[j].b;
      // (consecutive pieces of one cut, a polygon's sides: two pieces with a common end
      // overlap beyond it only if their other ends lie on one side of it, and ends certified
      // on opposite sides of it along an axis never do. Asked before the collinearity below,
      // whose orient2d is nearly zero on the sides of a fine polygon)
      if ((a == c && opposite_sides(pts, a, b, d)) || (a == d && opposite_sides(pts, a, b, c)) ||
          (b == c && opposite_sides(pts, b, a, d)) || (b == d && opposite_sides(pts, b, a, c)))
        continue;
      // (cuts of one plane class: one line, known without arithmetic)
      if (line[i] != line[j] &&
          (orient2d_points(pts, k, a, b, c) != 0 || orient2d_points(pts, k, a, b, d) != 0))
        continue;
      int dir = 0;
      const int axis = axis_apart(pts, k, a, b, dir);
      auto lt = [&](int32_t p, int32_t r) { return compare_coord(pts, axis, p, r) < 0; };
      const int32_t lo1 = lt(a, b) ? a : b, hi1 = lo1 == a ? b : a;
      const int32_t lo2 = lt(c, d) ? c : d, hi2 = lo2 == c ? d : c;
      if (lt(lo2, hi1) && lt(lo1, hi2)) prim[i] = prim[j] = -1;
    }
  for (size_t i = 0; i < uc.size(); ++i)
    if (prim[i] >= 0) uc[i].tag = kGeneralSimpleTag + prim[i];
  cons = std::move(uc);
}

// Whether piece x (cut by a triangle's plane) lies on the line of an edge of its face: the
// cutting plane holds two of the face's corners (exact)
bool along_face_edge(const Soup& soup, const GSeg& x) {
  const int32_t* v = soup.tv(x.face);
  const int32_t* g = soup.tv(x.cut.tri);
  int on = 0;
  for (int e = 0; e < 3; ++e)
    on += orient3d(soup.vp(g[0]), soup.vp(g[1]), soup.vp(g[2]), soup.vp(v[e])) == 0;
  return on >= 2;
}

// Removes in place the pieces of `res` (per block of pairs, in order) that drop(state, x, box)
// drops (then `box` holds the piece), with a fresh State per block: a block is the same pairs
// at any thread count. Returns them as (face, box), sorted by face.
template <class State, class Drop>
std::vector<std::pair<int32_t, Box>> remove_pieces(std::vector<std::vector<GSeg>>& res, int threads,
                                                   Drop&& drop) {
  std::vector<std::vector<std::pair<int32_t, Box>>> kb(res.size());
  parallel_for(static_cast<int64_t>(res.size()), threads, [&](int64_t blk) {
    State state;
    auto& r = res[blk];
    size_t n = 0;
    for (const GSeg& x : r) {
      Box b;
      if (drop(state, x, b)) {
        kb[blk].push_back({x.face, b});
        continue;
      }
      r[n++] = x;
    }
    r.resize(n);
  }, 1);
  std::vector<std::pair<int32_t, Box>> out;
  for (auto& v : kb) out.insert(out.end(), v.begin(), v.end());
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

// The pieces of `res` on faces the grid may decide (grid_drops) whose cells are all killed
// for the face's primitive (general.hpp): removed, as remove_pieces. (A coplanar piece lies
// on a face in coplanar contact: never dropped.)
std::vector<std::pair<int32_t, Box>> drop_killed_pieces(const Soup& soup, const KillGrid& kills,
                                                        const std::vector<uint8_t>& grid_drops,
                                                        std::vector<std::vector<GSeg>>& res,
                                                        int threads) {
  return remove_pieces<RecentEndBoxes>(res, threads, [&](RecentEndBoxes& ends, const GSeg& x, Box& b) {
    if (!grid_drops[x.face] || x.cut.tri < 0) return false;
    const int32_t P = soup.tri_prim[x.face];
    double m[3];
    approx_middle(soup, x, m);
    if (!kills.maybe_killed(P, m)) return false;
    const Box p = ends.get(soup, x.p), q = ends.get(soup, x.q);
    if (!kills.segment_killed(soup, P, p, q, x.face, x.cut.tri)) return false;
    b = p;
    b.add(q);
    return true;
  });
}

// The pieces of `res` on faces that may drop them (may_drop) lying strictly inside or outside
// a convex primitive whose membership there fixes the tree over the face's primitive
// (convex_kill.hpp): removed, as remove_pieces. Never a piece along an edge of its face: it
// is the edge's barrier (classify.cpp, visit_across), and without it a group of the face,
// where P does not matter, joins one of the face across, which may coincide with another
// surface and be output as the lowest copy even there.
std::vector<std::pair<int32_t, Box>> drop_convex_killed_pieces(const Soup& soup, const ConvexKillers& killers,
                                                               const std::vector<uint8_t>& may_drop,
                                                               std::vector<std::vector<GSeg>>& res,
                                                               int threads) {
  return remove_pieces<ConvexKillers::Block>(res, threads, [&](ConvexKillers::Block& block, const GSeg& x, Box& b) {
    return may_drop[x.face] && x.cut.tri >= 0 && !along_face_edge(soup, x) &&
           killers.killed(soup.tri_prim[x.face], soup.tri_prim[x.cut.tri], x, b, block);
  });
}

std::string face_name(const Soup& s, int32_t t) {
  std::ostringstream o;
  o << s.who(s.tri_prim[t]) << " (face " << s.tri_orig[t] << ")";
  return o.str();
}

// Pieces on a face above which their crossings are sought by a sweep, not over all pairs
constexpr int32_t kSweepPieces = 48;

// Output triangles above which the freed tessellations are returned to the system before the
// T-junction split (a peak-memory saving that matters only for large results)
constexpr size_t kTrimAfterTriangles = size_t(1) << 18;

}  // namespace

void evaluate_general(const Soup& soup, const std::vector<Bvh>& bvhs, const CsgTree& tree,
                      const std::vector<std::pair<int32_t, int32_t>>& pairs,
                      const std::vector<uint8_t>& active, const std::vector<int32_t>& nb_begin,
                      const std::vector<int32_t>& nb_list, const std::vector<uint8_t>& trim_dead,
                      int threads, std::vector<double>& V, std::vector<int64_t>& F,
                      GeneralStats& st, const std::vector<uint8_t>* winding,
                      const KillGrid* kills, bool convex_kill) {
  const int32_t nt = soup.n_tris();
  PointTable pts(&soup);
  auto t_last = std::chrono::steady_clock::now();
  auto lap_us = [&](int64_t& into) {  // the time since the last lap, into a sub-phase counter
    auto t = std::chrono::steady_clock::now();
    into += std::chrono::duration_cast<std::chrono::microseconds>(t - t_last).count();
    t_last = t;
  };
  // the dead faces: the ordinary path's, and the exposed faces (trim.hpp), which coplanar
  // contact (a cutter flush with what it cuts) keeps from being dead by boxes alone
  std::vector<uint8_t> dead(trim_dead);
  st.exposed_faces = mark_exposed_faces(soup, tree, nb_begin, nb_list, winding, dead, threads);

  // 1. the pieces of every pair's closed intersection
  // (pieces on dead faces are not needed: those faces are discarded whole; coplanar pieces
  // inside flat patches of the other surface are not constraints, inside_flat_patch)
  // (per block of pairs, in pair order: a container per pair would cost more than the
  // pieces where most candidate pairs do not meet)
  constexpr int64_t kPairBlock = 1024;
  const int64_t nblocks = (static_cast<int64_t>(pairs.size()) + kPairBlock - 1) / kPairBlock;
  std::vector<std::vector<GSeg>> res(nblocks);
  std::vector<int64_t> flat_pieces(nblocks, 0), one_sided(nblocks, 0);
  // per primitive and side (front, behind): the nodes its membership there fixes
  std::vector<std::vector<int32_t>> forced(2 * static_cast<size_t>(soup.n_prims));
  for (int32_t q = 0; q < soup.n_prims; ++q)
    for (int b = 0; b < 2; ++b) forced[2 * static_cast<size_t>(q) + b] = tree.fixed_nodes(q, b == 1);
  // per triangle, bit j: edge j lies inside its flat patch (its coplanar pieces on other
  // faces are not constraints: inside_flat_patch), so coplanar pair tests do not clip it. Cap
  // fans are made of such edges, and most coplanar pairs are two slivers of two caps. Not an
  // edge between a dead and a live triangle: where a later primitive's face coincides with
  // the patch, the patch's copy is output only on the live side (a dead triangle is never
  // output, so the later copy is there), and a group of the later face must not span both
  // (covered_by_lower, classify.cpp, discards it whole on a sample of the live side).
  std::vector<uint8_t> inner_edges(nt, 0);
  parallel_for(nt, threads, [&](int64_t t) {
    const int32_t* v = soup.tv(static_cast<int32_t>(t));
    for (int j = 0; j < 3; ++j)
      if (inside_flat_patch(soup, static_cast<int32_t>(t), v[j], v[(j + 1) % 3], winding) &&
          dead[t] == dead[soup.adj[3 * t + j] / 3])
        inner_edges[t] |= 1 << j;
  }, 1024);
  std::vector<uint8_t> coplanar_pair(pairs.size(), 0);  // coplanar, in contact
  std::vector<uint8_t> meet_pair(pairs.size(), 0);      // perhaps in contact (closed)
  // per block: (triangle, input vertex of another primitive lying on its plane that perhaps
  // touches it): the only vertices that can touch an edge of the output on that triangle
  // from outside the edge (output, step 6)
  std::vector<std::vector<std::pair<int32_t, int32_t>>> on_other(nblocks);
  parallel_for(nblocks, threads, [&](int64_t blk) {
    const int64_t pend = std::min<int64_t>((blk + 1) * kPairBlock, pairs.size());
    for (int64_t i = blk * kPairBlock; i < pend; ++i) {
      GSeg g[8];
      auto [t1, t2] = pairs[i];
      bool coplanar = false;
      int skipped = 0;
      bool meet = false;
      uint8_t on_plane = 0;
      int n = tri_tri_general(soup, t1, t2, g, inner_edges.data(), &coplanar, &skipped, &meet, &on_plane);
      coplanar_pair[i] = coplanar;
      meet_pair[i] = meet;
      // (a coplanar pair with pieces: a vertex of one on an edge of the other's output ends
      // pieces along that edge, and is found as an open end there)
      if (meet && (!coplanar || n == 0))
        for (int c = 0; c < 6; ++c)
          if (on_plane >> c & 1) on_other[blk].push_back({c < 3 ? t2 : t1, soup.tv(c < 3 ? t1 : t2)[c % 3]});
      flat_pieces[blk] += skipped;
      // a piece along an edge of the other triangle y lying in the face's plane (coplanar:
      // the cut is the extra plane through y's edge; else two of y's corners on the plane)
      auto one_sided_edge_piece = [&](const GSeg& x) {
        const int32_t y = x.face == t1 ? t2 : t1;
        const size_t P = static_cast<size_t>(soup.tri_prim[x.face]);
        const int32_t Q = soup.tri_prim[y];
        // (before any predicate: the other primitive lies under a node P fixes on some side)
        if (!tree.leaves_under_any(Q, forced[2 * P]) && !tree.leaves_under_any(Q, forced[2 * P + 1]))
          return false;
        const int32_t* yv = soup.tv(y);
        if (x.cut.tri < 0) {
          auto corner = [&](int32_t p) { return p == yv[0] || p == yv[1] || p == yv[2]; };
          return corner(x.cut.c) && corner(x.cut.d) &&
                 one_sided_piece(soup, tree, forced, x.face, y, x.cut.c, x.cut.d, winding);
        }
        // (y's corners on the face's plane: the pair test's signs, on_plane)
        const int y_on = y == t2 ? on_plane >> 3 : on_plane & 7;
        int32_t on[3], n_on = 0;
        for (int e = 0; e < 3; ++e)
          if (y_on >> e & 1) on[n_on++] = yv[e];
        return n_on == 2 && one_sided_piece(soup, tree, forced, x.face, y, on[0], on[1], winding);
      };
      for (int j = 0; j < n; ++j) {
        if (dead[g[j].face]) continue;
        if (one_sided_edge_piece(g[j])) {
          ++one_sided[blk];
          continue;
        }
        res[blk].push_back(g[j]);
      }
    }
  }, 1);
  // Per triangle: whether another surface may touch it (a pair that may meet; every
  // triangle of a self-intersecting primitive). A point strictly inside an edge of a clean
  // triangle t lies on another primitive's face (an intersection point, a crossing of pieces,
  // or a vertex: a vertex of t's own primitive there would be a self-intersection), and
  // that face's box meets t's, so it is in a pair with t that meets; a triangle output whole
  // with no such pair has no T-junction to split (output, step 6).
  std::vector<uint8_t> touched_by_other(nt, 0);
  for (size_t i = 0; i < pairs.size(); ++i)
    if (meet_pair[i]) touched_by_other[pairs[i].first] = touched_by_other[pairs[i].second] = 1;
  release(meet_pair);
  // the triangles with vertices perhaps touching them, and those vertices (on_other); of a
  // self-intersecting primitive, whose vertices may touch its own faces (no pair tells), all
  std::vector<uint8_t> touched_face(nt, 0), touching_vertex(static_cast<size_t>(soup.n_verts()), 0);
  for (const auto& blk : on_other)
    for (const auto& [f, v] : blk) touched_face[f] = touching_vertex[v] = 1;
  parallel_release(on_other, threads);
  std::vector<uint8_t> self_touching(soup.n_prims, 0);  // a self-intersecting primitive
  if (winding)
    for (int32_t t = 0; t < nt; ++t)
      if ((*winding)[soup.tri_prim[t]]) {
        touched_by_other[t] = 1;
        self_touching[soup.tri_prim[t]] = 1;
      }
  for (int64_t x : flat_pieces) st.flat_patch_pieces += x;
  for (int64_t x : one_sided) st.one_sided_pieces += x;
  // per face, the live triangles of primitives before its own exactly coplanar with it that
  // it meets (two coplanar triangles overlapping in area have pieces: each one's edges inside
  // the other): where one of them covers a group of the face, the group is discarded without
  // a ray (classify.cpp, covered_by_lower)
  std::vector<int32_t> cop_begin(nt + 1, 0), cop_list;
  {
    std::vector<std::pair<int32_t, int32_t>> lower;  // (face, coplanar triangle before it)
    for (size_t i = 0; i < pairs.size(); ++i) {
      if (!coplanar_pair[i]) continue;
      auto [a, b] = std::minmax(pairs[i].first, pairs[i].second);
      if (soup.tri_prim[a] == soup.tri_prim[b] || dead[a] || dead[b]) continue;
      lower.push_back({b, a});
    }
    std::sort(lower.begin(), lower.end());
    lower.erase(std::unique(lower.begin(), lower.end()), lower.end());
    for (const auto& fl : lower) {
      ++cop_begin[fl.first + 1];
      cop_list.push_back(fl.second);
    }
    for (int32_t t = 0; t < nt; ++t) cop_begin[t + 1] += cop_begin[t];
  }
  // plane classes: triangles with exactly one supporting plane (a flat patch of one
  // primitive, soup.plane_id, joined across the coplanar pairs) are named by the smallest of
  // them, so a crossing of two cutting planes on coplanar faces of several primitives is one
  // three-plane key (one point, no exact equality test to merge its copies) and a line is
  // named the same on all of them
  std::vector<int32_t> pclass(soup.plane_id.begin(), soup.plane_id.end());
  {
    auto find = [&](int32_t x) {
      while (pclass[x] != x) x = pclass[x] = pclass[pclass[x]];
      return x;
    };
    for (int32_t t = 0; t < nt; ++t) pclass[t] = find(t);
    for (size_t i = 0; i < pairs.size(); ++i) {
      if (!coplanar_pair[i]) continue;
      int32_t ra = find(pairs[i].first), rb = find(pairs[i].second);
      if (ra < rb) pclass[rb] = ra;
      else if (rb < ra) pclass[ra] = rb;
    }
    for (int32_t t = 0; t < nt; ++t) pclass[t] = find(t);
  }
  auto plane_class = [&](int32_t plane) { return plane < nt ? pclass[plane] : plane; };
  // the faces whose pieces may be dropped as pseudo-intersections (header: from the grid; and
  // inside or outside a convex primitive fixing the tree, convex_kill.hpp): of a clean
  // primitive, in no coplanar contact (a part of such a face may coincide with another
  // surface, and be output as the lowest copy even where its own primitive does not matter)
  std::optional<ConvexKillers> convex_killers;
  if (convex_kill) convex_killers.emplace(soup, tree, forced, winding, threads);
  const bool use_convex = convex_killers && !convex_killers->empty();
  const bool grid_kills = kills && !kills->empty();
  std::vector<uint8_t> may_drop;
  if (grid_kills || use_convex) {
    may_drop.assign(nt, 1);
    for (size_t i = 0; i < pairs.size(); ++i)
      if (coplanar_pair[i]) may_drop[pairs[i].first] = may_drop[pairs[i].second] = 0;
    if (winding)
      for (int32_t t = 0; t < nt; ++t)
        if ((*winding)[soup.tri_prim[t]]) may_drop[t] = 0;
  }
  release(coplanar_pair);
  // (a piece in cells killed for its face's primitive is dropped before its points are built)
  std::vector<std::pair<int32_t, Box>> prekilled;  // (face, a box holding the piece), by face
  if (grid_kills) prekilled = drop_killed_pieces(soup, *kills, may_drop, res, threads);
  st.killed_pieces = static_cast<int64_t>(prekilled.size());
  if (use_convex) {
    auto more = drop_convex_killed_pieces(soup, *convex_killers, may_drop, res, threads);
    st.convex_killed_pieces = static_cast<int64_t>(more.size());
    const size_t from_grid = prekilled.size();
    prekilled.insert(prekilled.end(), more.begin(), more.end());
    std::inplace_merge(prekilled.begin(), prekilled.begin() + from_grid, prekilled.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
  }
  // the faces that lost a piece (one whose pieces all go is not tessellated: classify.cpp,
  // mixed_groups)
  std::vector<uint8_t> killed_face;
  if (!may_drop.empty()) {
    killed_face.assign(nt, 0);
    for (const auto& fb : prekilled) killed_face[fb.first] = 1;
  }
  lap_us(st.us_pieces);

  // 2. extra planes (through an edge, off its face's plane) and the implicit points
  PointPlanes planes(soup, pclass);
  const PlaneCollinear plane_collinear(pts, planes, pclass);
  std::unordered_map<std::tuple<int32_t, int32_t, int32_t>, int32_t, ThreeIdsHash> xplane;
  auto plane_id = [&](int32_t c, int32_t d, int32_t k, int32_t face) {
    auto key = std::make_tuple(c, d, k);
    auto it = xplane.find(key);
    if (it != xplane.end()) return it->second;
    double r[3] = {soup.vp(c)[0], soup.vp(c)[1], soup.vp(c)[2]};
    r[k] += std::fabs(r[k]) >= 1.0 ? std::fabs(r[k]) : 1.0;
    const int32_t* f = soup.tv(face);
    if (orient3d(soup.vp(f[0]), soup.vp(f[1]), soup.vp(f[2]), r) == 0) {
      std::ostringstream s;
      s << "coplanar contact on " << face_name(soup, face)
        << ": no exact auxiliary plane through an edge; not supported yet";
      throw UnsupportedError(s.str());
    }
    int32_t id = pts.add_plane(soup.vp(c), soup.vp(d), r);
    planes.add_extra_plane(id, c, d);
    xplane.emplace(key, id);
    return id;
  };
  struct RawSeg {
    int32_t face;
    PointKey p, q;
    int32_t cut;
  };
  std::vector<RawSeg> raw;
  std::vector<PointKey> keys;
  // The plane of a point's key: an extra plane through (c, d) that is the plane of a
  // triangle with that edge is named by that triangle's class (CAD: the plane through an
  // axis-parallel edge along an axis is often a face's), so the key is the same as the
  // crossing of that face's plane with the edge, and no exact test merges the two.
  std::vector<int32_t> extra_as_class;  // per extra plane: that class, -1 none, -2 not known yet
  auto key_plane = [&](int32_t c, int32_t d, int32_t k, int32_t face) {
    const int32_t x = plane_id(c, d, k, face);
    const size_t i = static_cast<size_t>(x - nt);
    if (extra_as_class.size() <= i) extra_as_class.resize(i + 1, -2);
    if (extra_as_class[i] == -2) {
      const double* r[3];
      pts.plane_points(x, r);
      extra_as_class[i] = -1;
      planes.edge_faces(c, d, [&](int32_t t) {
        const int32_t* v = soup.tv(t);
        if (extra_as_class[i] < 0 && orient3d(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]), r[2]) == 0)
          extra_as_class[i] = pclass[t];
      });
    }
    return extra_as_class[i] >= 0 ? extra_as_class[i] : x;
  };
  // (each implicit key with the raw segment end it names, 2 i or 2 i + 1: sorted once, they
  // give every end its key's index, where a search per end cost a fifth of the phase)
  std::vector<std::pair<PointKey, int32_t>> key_refs;
  auto to_key = [&](const GEnd& e, int32_t face, int32_t ref) {
    if (e.kind == 0) return PointKey{static_cast<uint8_t>(PKind::Input), e.a, 0, 0};
    int32_t pl = e.kind == 1 ? e.c : key_plane(e.c, e.d, e.k, face);
    PointKey k{static_cast<uint8_t>(PKind::LPI), e.a, e.b, pl};
    key_refs.push_back({k, ref});
    return k;
  };
  for (const auto& r : res)
    for (const GSeg& g : r) {
      RawSeg x;
      const int32_t ref = 2 * static_cast<int32_t>(raw.size());
      x.face = g.face;
      x.p = to_key(g.p, g.face, ref);
      x.q = to_key(g.q, g.face, ref + 1);
      x.cut = g.cut.tri >= 0 ? g.cut.tri : plane_id(g.cut.c, g.cut.d, g.cut.k, g.face);
      st.coplanar_pieces += g.cut.tri < 0;
      raw.push_back(x);
    }
  parallel_release(res, threads);
  parallel_sort(key_refs, threads);
  std::vector<int32_t> key_of_end(2 * raw.size(), -1);  // per raw end: its key's index in keys
  for (size_t i = 0; i < key_refs.size(); ++i) {
    if (i == 0 || !(key_refs[i].first == key_refs[i - 1].first)) keys.push_back(key_refs[i].first);
    key_of_end[key_refs[i].second] = static_cast<int32_t>(keys.size()) - 1;
  }
  release(key_refs);
  // Keys with one plane triple are one point: only the smallest of them is constructed (so
  // the smallest id of every class of equal points, canon below, is the same construction
  // as if all were), the others are its aliases. `named`: triple -> point id.
  std::unordered_map<PlaneTriple, int32_t, ThreeIdsHash> named;
  named.reserve(keys.size());
  std::vector<PointKey> built;      // the keys to construct, appended from id `base`
  std::vector<PlaneTriple> triple;  // per constructed implicit point
  // An edge's line meets one plane once: LPI keys of one edge with triangles of one plane
  // class are one point too (edges inside a flat patch, which name no line, have them).
  std::unordered_map<std::tuple<int32_t, int32_t, int32_t>, int32_t, ThreeIdsHash> edge_plane;
  auto point_of = [&](const PointKey& key, const PlaneTriple& t, int32_t base) {
    const int32_t id = base + static_cast<int32_t>(built.size());
    if (t[0] >= 0) {
      auto [it, added] = named.try_emplace(t, id);
      if (!added) {
        ++st.merged_by_planes;
        return it->second;
      }
    } else if (key.kind == static_cast<uint8_t>(PKind::LPI) && key.c < nt) {
      auto [it, added] = edge_plane.try_emplace(std::make_tuple(key.a, key.b, pclass[key.c]), id);
      if (!added) {
        ++st.merged_by_planes;
        return it->second;
      }
    }
    built.push_back(key);
    triple.push_back(t);
    return id;
  };
  std::vector<int32_t> key_id(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) key_id[i] = point_of(keys[i], planes.lpi(keys[i]), pts.n_input());
  const int32_t first = pts.append(built, threads);
  if (first != pts.n_input()) throw InternalError("general path: the point table was not empty");
  release(built);
  // (sorted by the keys' own order, then named by their points: the order of the pieces is
  // that of the keys, whichever copies were built)
  std::vector<FSeg> segs;
  const int32_t kInputBase = -1 - pts.n_input();  // input vertex v sorts as kInputBase + v
  auto order_of = [&](const PointKey& k, size_t end) {
    return k.kind == static_cast<uint8_t>(PKind::Input) ? kInputBase + k.a : key_of_end[end];
  };
  segs.resize(raw.size());
  parallel_for(static_cast<int64_t>(raw.size()), threads, [&](int64_t i) {
    const RawSeg& r = raw[i];
    segs[i] = {r.face, order_of(r.p, 2 * i), order_of(r.q, 2 * i + 1), r.cut};
  }, 4096);
  release(raw);
  release(key_of_end);
  st.segments = static_cast<int64_t>(segs.size());
  parallel_sort(segs, threads, [](const FSeg& a, const FSeg& b) {
    return std::tie(a.face, a.p, a.q, a.cut) < std::tie(b.face, b.p, b.q, b.cut);
  });
  for (FSeg& g : segs) {
    g.p = g.p < 0 ? g.p - kInputBase : key_id[g.p];
    g.q = g.q < 0 ? g.q - kInputBase : key_id[g.q];
  }
  release(keys);
  release(key_id);
  int64_t merged = 0;
  std::vector<int32_t> parent;
  PointMergeIndex merge_index;
  std::vector<int32_t> canon = merge_equal_points(pts, parent, merge_index, merged, threads);
  planes.index_points(pts, canon, triple);
  lap_us(st.us_points);

  // 3. per face: segments (canonical endpoints) and their crossings
  std::vector<int32_t> faces;
  std::vector<int32_t> fbeg;
  for (size_t i = 0; i < segs.size(); ++i) {
    if (i == 0 || segs[i].face != segs[i - 1].face) {
      faces.push_back(segs[i].face);
      fbeg.push_back(static_cast<int32_t>(i));
    }
  }
  fbeg.push_back(static_cast<int32_t>(segs.size()));
  st.touched_faces = static_cast<int64_t>(faces.size());
  std::vector<int> axis(faces.size());
  std::vector<std::vector<PointKey>> fcross(faces.size());
  std::vector<std::vector<PlaneTriple>> fcross_planes(faces.size());  // parallel to fcross
  // per face: its pieces (canonical ends, p < q), and per crossing (parallel to fcross) the
  // two pieces it lies on
  std::vector<std::vector<FSeg>> fpieces(faces.size());
  std::vector<std::vector<std::pair<int32_t, int32_t>>> fcross_on(faces.size());
  std::vector<int64_t> covered_pieces(faces.size(), 0);
  // per face: the boxes of its pieces dropped as killed (classify.cpp: the groups they meet)
  std::vector<std::vector<Box>> killed_boxes(faces.size());
  parallel_for(static_cast<int64_t>(faces.size()), threads, [&](int64_t fi) {
    int32_t f = faces[fi];
    if (!prekilled.empty() && killed_face[f]) {
      auto it = std::lower_bound(prekilled.begin(), prekilled.end(), f,
                                 [](const std::pair<int32_t, Box>& a, int32_t x) { return a.first < x; });
      for (; it != prekilled.end() && it->first == f; ++it) killed_boxes[fi].push_back(it->second);
    }
    const int32_t* c = soup.tv(f);
    int k = dominant_axis(soup.vp(c[0]), soup.vp(c[1]), soup.vp(c[2]));
    axis[fi] = k;
    std::vector<FSeg>& ss = fpieces[fi];
    // a piece wholly inside a lower primitive's face (and not along a face edge, where it
    // marks a barrier) is dropped before its crossings are sought (covered_part, step 4)
    const bool prune = cop_begin[f] < cop_begin[f + 1] &&
                       !(winding && (*winding)[soup.tri_prim[f]]);
    std::unique_ptr<CoverTest> cover;
    const int32_t n_lower = cop_begin[f + 1] - cop_begin[f];
    if (prune) cover = std::make_unique<CoverTest>(soup, pts, planes, k, &cop_list[cop_begin[f]], n_lower);
    for (int32_t i = fbeg[fi]; i < fbeg[fi + 1]; ++i) {
      FSeg s = segs[i];
      s.p = canon[s.p];
      s.q = canon[s.q];
      if (s.p == s.q) continue;
      if (s.p > s.q) std::swap(s.p, s.q);
      if (cover && cover->covered_part(s.p, s.q)) {
        bool along = false;
        for (int e = 0; e < 3 && !along; ++e)
          along = on_face_edge(pts, planes, k, f, e, s.p) && on_face_edge(pts, planes, k, f, e, s.q);
        if (!along) {
          ++covered_pieces[fi];
          continue;
        }
      }
      ss.push_back(s);
    }
    std::vector<Box> bx(ss.size());
    for (size_t i = 0; i < ss.size(); ++i) bx[i] = segment_box(pts, ss[i].p, ss[i].q);
    // per piece, the plane class cutting its line out of the face (-1: not known); a point
    // on that plane by construction is on the line (the exact zero of orient2d is the
    // expensive case, and CAD scenes are full of points on other pieces' lines)
    std::vector<int32_t> line(ss.size());
    for (size_t i = 0; i < ss.size(); ++i) line[i] = planes.cut_line(pclass[f], ss[i].cut);
    // the pieces' ends projected once (stage 0 of orient2d_points, asked for every pair of
    // pieces whose boxes meet: three balls per test were most of the crossings' time)
    std::vector<std::array<Ball2, 2>> ball(ss.size());
    for (size_t i = 0; i < ss.size(); ++i)
      ball[i] = {projected_ball(pts, k, ss[i].p), projected_ball(pts, k, ss[i].q)};
    // the side of end e of piece j w.r.t. piece i's line (a zero known by construction first)
    auto side = [&](size_t i, size_t j, int e) {
      const int32_t r = e ? ss[j].q : ss[j].p;
      if (planes.on_plane(r, line[i])) return 0;
      return orient2d_points_from_balls(pts, k, ss[i].p, ss[i].q, r, ball[i][0], ball[i][1], ball[j][e]);
    };
    // a proper crossing of pieces i < j whose boxes meet: the point where they cross
    auto cross = [&](int32_t i, int32_t j) {
      const FSeg &a = ss[i], &b = ss[j];
      if (a.p == b.p || a.p == b.q || a.q == b.p || a.q == b.q) return;
      // (cuts of one plane class cut one line out of the face: no proper crossing)
      if (plane_class(a.cut) == plane_class(b.cut)) return;
      int o1 = side(i, j, 0), o2 = side(i, j, 1);
      if (o1 * o2 >= 0) return;
      int o3 = side(j, i, 0), o4 = side(j, i, 1);
      if (o3 * o4 >= 0) return;
      int32_t t3[3] = {plane_class(f), plane_class(a.cut), plane_class(b.cut)};
      std::sort(t3, t3 + 3);
      fcross[fi].push_back(PointKey{static_cast<uint8_t>(PKind::TPI), t3[0], t3[1], t3[2]});
      fcross_planes[fi].push_back(PointPlanes::crossing(
          pclass[f], planes.cut_line(pclass[f], a.cut), planes.cut_line(pclass[f], b.cut)));
      fcross_on[fi].push_back({i, j});
    };
    // The pairs whose boxes meet: all pairs on a face with few pieces, else a sweep along the
    // longer of the face's two projected axes (a cap crossed by hundreds of pieces made all
    // pairs a cost). The crossings come in the sweep's order: their points and where they
    // split their pieces do not depend on it (points come from sorted keys, step 3).
    const int32_t n = static_cast<int32_t>(ss.size());
    if (n <= kSweepPieces) {
      for (int32_t i = 0; i < n; ++i)
        for (int32_t j = i + 1; j < n; ++j)
          if (bx[i].overlaps(bx[j])) cross(i, j);
    } else {
      const Box& fb = soup.tri_box[f];
      const int i1 = (k + 1) % 3, i2 = (k + 2) % 3;
      const int ax = fb.hi[i1] - fb.lo[i1] >= fb.hi[i2] - fb.lo[i2] ? i1 : i2;
      std::vector<int32_t> by_lo(n);
      for (int32_t i = 0; i < n; ++i) by_lo[i] = i;
      std::sort(by_lo.begin(), by_lo.end(), [&](int32_t x, int32_t y) {
        return bx[x].lo[ax] != bx[y].lo[ax] ? bx[x].lo[ax] < bx[y].lo[ax] : x < y;
      });
      for (int32_t u = 0; u < n; ++u) {
        const int32_t i = by_lo[u];
        for (int32_t w = u + 1; w < n && bx[by_lo[w]].lo[ax] <= bx[i].hi[ax]; ++w)
          if (bx[i].overlaps(bx[by_lo[w]])) cross(std::min(i, by_lo[w]), std::max(i, by_lo[w]));
      }
    }
  }, 8);
  for (int64_t x : covered_pieces) st.covered_parts += x;
  release(prekilled);
  lap_us(st.us_crossings);
  // the crossings' points, per face parallel to fcross: the same key built in several faces
  // is one point (any of its triples names it; the largest is taken, so a named one wins
  // over none)
  struct Crossing {
    PointKey key;
    PlaneTriple planes;
    int32_t fi, j;
  };
  std::vector<Crossing> all_cross;
  std::vector<std::vector<int32_t>> fcross_id(faces.size());
  for (size_t fi = 0; fi < fcross.size(); ++fi) {
    fcross_id[fi].resize(fcross[fi].size());
    for (size_t j = 0; j < fcross[fi].size(); ++j)
      all_cross.push_back({fcross[fi][j], fcross_planes[fi][j], static_cast<int32_t>(fi),
                           static_cast<int32_t>(j)});
  }
  release(fcross_planes);
  parallel_sort(all_cross, threads, [](const Crossing& x, const Crossing& y) {
    return std::tie(x.key, x.planes) < std::tie(y.key, y.planes);
  });
  const int32_t tfirst = pts.size();
  st.crossings = 0;
  for (size_t b = 0; b < all_cross.size();) {
    size_t e = b + 1;
    while (e < all_cross.size() && all_cross[e].key == all_cross[b].key) ++e;
    const int32_t id = point_of(all_cross[b].key, all_cross[e - 1].planes, tfirst);
    for (size_t i = b; i < e; ++i) fcross_id[all_cross[i].fi][all_cross[i].j] = id;
    ++st.crossings;
    b = e;
  }
  release(all_cross);
  release(named);
  if (pts.append(built, threads) != tfirst) throw InternalError("general path: crossing ids");
  release(built);
  st.points = pts.size() - pts.n_input();
  if (static_cast<int32_t>(merge_index.box.size()) != tfirst) throw InternalError("general path: merged points");
  canon = merge_equal_points(pts, parent, merge_index, merged, threads);
  release(merge_index.box);
  release(merge_index.bvh);
  st.merged_points = merged;
  planes.index_points(pts, canon, triple);
  lap_us(st.us_points);

  // 4. tessellation of every touched face
  std::vector<int32_t> tess_of(nt, -1);
  std::vector<FaceTess> tess(faces.size());
  std::vector<int64_t> covered_parts(faces.size(), 0);
  // per face edge: a piece lies along it (classification carries no label across it)
  std::vector<uint8_t> edge_barrier(3 * static_cast<size_t>(nt), 0);
  // a line in a face: its intersection with a plane (a triangle's, named by its plane class
  // so coplanar triangles name one line, or an extra plane)
  auto line_of_plane = plane_class;
  for (size_t i = 0; i < faces.size(); ++i) tess_of[faces[i]] = static_cast<int32_t>(i);
  parallel_for(static_cast<int64_t>(faces.size()), threads, [&](int64_t fi) {
    int32_t f = faces[fi];
    const int32_t* c = soup.tv(f);
    int k = axis[fi];
    auto local = [&](int32_t id) {
      id = canon[id];
      for (int e = 0; e < 3; ++e)
        if (canon[c[e]] == id) return c[e];
      return id;
    };
    TessInput in;
    in.axis = k;
    in.face = f;
    in.collinear = &plane_collinear;
    in.permissive = true;
    for (int e = 0; e < 3; ++e) in.corner[e] = c[e];
    // The points with the lines they lie on (tessellate.hpp: collinear triples known without
    // arithmetic): a piece's ends lie on the face's line with its cutting plane, a crossing
    // on the lines of its two cutting planes, and points on a face edge on that edge's line.
    const std::vector<FSeg>& ss = fpieces[fi];
    std::vector<int32_t> ends;
    for (const FSeg& sg : ss) {
      int32_t a = local(sg.p), b = local(sg.q);
      if (a != b) ends.insert(ends.end(), {a, b});
    }
    std::sort(ends.begin(), ends.end());
    ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
    std::vector<uint8_t> on_edges(ends.size());  // bit e: on the line of face edge e
    // (most ends are off the edges' lines, which the ball filter tells from each point's ball
    // made once, before the lines' lookups and the exact stages)
    const Ball2 corner_ball[3] = {projected_ball(pts, k, c[0]), projected_ball(pts, k, c[1]),
                                  projected_ball(pts, k, c[2])};
    for (size_t j = 0; j < ends.size(); ++j) {
      const Ball2 b = projected_ball(pts, k, ends[j]);
      for (int e = 0; e < 3; ++e)
        if (orient2d_ball_filter(corner_ball[e], corner_ball[(e + 1) % 3], b) == kUncertain &&
            on_face_edge(pts, planes, k, f, e, ends[j]))
          on_edges[j] |= 1 << e;
    }
    auto edges_of = [&](int32_t p) {
      return on_edges[std::lower_bound(ends.begin(), ends.end(), p) - ends.begin()];
    };
    std::vector<std::pair<int32_t, int32_t>> pl;  // (point, line)
    std::vector<uint8_t> is_con(ss.size(), 0);  // the piece is a constraint (not along an edge)
    // The points the tessellation needs: ends of constraints and crossings (where covered
    // parts are dropped, `prune` below, the ends of the parts still there). A piece along a
    // face edge is no constraint: it makes the edge a barrier (classification carries no
    // label across it, so the edge's points do not matter there), and its ends alone are not
    // needed (the output keeps a point on a face edge only where an essential piece ends,
    // prune_faces; one another face needs is restored by the T-junction split). Inserted,
    // such an end (two triangles of a flat patch split a piece along the edge where their
    // diagonal meets it: every box of a CAD scene standing on another's face) made the face's
    // first tessellation unfit for the output and the face was tessellated again.
    const bool prune = cop_begin[f] < cop_begin[f + 1] &&
                       !(winding && (*winding)[soup.tri_prim[f]]);
    std::vector<int32_t> needed;
    bool any_along = false;
    for (size_t i = 0; i < ss.size(); ++i) {
      int32_t a = local(ss[i].p), b = local(ss[i].q);
      if (a == b) continue;
      int32_t line = line_of_plane(ss[i].cut);
      pl.push_back({a, line});
      pl.push_back({b, line});
      const int along = edges_of(a) & edges_of(b);  // the piece lies on a face edge
      for (int e = 0; e < 3; ++e)
        if (along >> e & 1) edge_barrier[3 * static_cast<size_t>(f) + e] = 1;
      if (!along) {
        // (tag: the piece, until simple_tags)
        in.cons.push_back({std::min(a, b), std::max(a, b), static_cast<int32_t>(i)});
        is_con[i] = 1;
        if (!prune) needed.insert(needed.end(), {a, b});
      } else {
        any_along = true;
      }
    }
    for (size_t j = 0; j < ends.size(); ++j)
      for (int e = 0; e < 3; ++e)
        if (on_edges[j] >> e & 1) pl.push_back({ends[j], edge_line(e)});
    std::vector<std::pair<int32_t, int32_t>> on_piece;  // (piece, crossing point)
    for (size_t j = 0; j < fcross[fi].size(); ++j) {
      const PointKey& key = fcross[fi][j];
      int32_t x = local(fcross_id[fi][j]);
      for (int32_t plane : {key.a, key.b, key.c})
        if (plane != pclass[f]) pl.push_back({x, line_of_plane(plane)});
      if (!prune) needed.push_back(x);
      else {
        on_piece.push_back({fcross_on[fi][j].first, x});
        on_piece.push_back({fcross_on[fi][j].second, x});
      }
    }
    if (prune) {
      // the parts of the pieces between the points on them; those inside a face of a
      // primitive before f's are dropped (covered_part), and the points only they need
      std::sort(on_piece.begin(), on_piece.end());
      CoverTest cover(soup, pts, planes, k, &cop_list[cop_begin[f]],
                      cop_begin[f + 1] - cop_begin[f]);
      in.cons.clear();
      std::vector<int32_t> along_line;
      size_t h = 0;
      for (size_t i = 0; i < ss.size(); ++i) {
        along_line.clear();
        for (; h < on_piece.size() && on_piece[h].first == static_cast<int32_t>(i); ++h)
          along_line.push_back(on_piece[h].second);
        if (!is_con[i]) continue;
        int32_t a = local(ss[i].p), b = local(ss[i].q);
        order_along(pts, k, a, b, along_line);
        for (size_t j = 0; j + 1 < along_line.size(); ++j) {
          int32_t u = along_line[j], v = along_line[j + 1];
          if (cover.covered_part(u, v)) {
            ++covered_parts[fi];
            continue;
          }
          in.cons.push_back({std::min(u, v), std::max(u, v), 0});
          needed.insert(needed.end(), {u, v});
        }
      }
    }
    if (prune || any_along) {
      std::sort(needed.begin(), needed.end());
      needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
      pl.erase(std::remove_if(pl.begin(), pl.end(),
                              [&](const std::pair<int32_t, int32_t>& x) {
                                return !std::binary_search(needed.begin(), needed.end(), x.first);
                              }),
               pl.end());
    }
    add_points_with_lines(pl, in);
    if (!prune) simple_tags(soup, pts, planes, k, f, ss, pclass, winding, in.cons);
    std::sort(in.cons.begin(), in.cons.end(), [](const TessInput::Con& x, const TessInput::Con& y) {
      return std::tie(x.a, x.b) < std::tie(y.a, y.b);
    });
    in.cons.erase(std::unique(in.cons.begin(), in.cons.end(),
                              [](const TessInput::Con& x, const TessInput::Con& y) {
                                return x.a == y.a && x.b == y.b;
                              }),
                  in.cons.end());
    FaceTess& ft = tess[fi];
    ft.face = f;
    ft.axis = k;
    tessellate_face(pts, in, ft.tris);
    ft.index_boundary_pieces();
  }, 4);
  parallel_release(fcross, threads);
  parallel_release(fcross_id, threads);
  parallel_release(fcross_on, threads);
  parallel_release(fpieces, threads);
  for (int64_t x : covered_parts) st.covered_parts += x;
  lap_us(st.us_tessellate);

  // 5. classification
  ClassifyInput cin{&soup, &pts, &tree, &bvhs, &active, &nb_begin, &nb_list, &tess_of, &tess, &dead,
                    winding, &edge_barrier, &cop_begin, &cop_list, nullptr, &pclass, &forced};
  cin.dropped_boxes = &killed_boxes;
  cin.dropped_faces = killed_face.empty() ? nullptr : &killed_face;
  if (grid_kills) {
    cin.killed_cells = kills;
    cin.grid_faces = &may_drop;
  }
  ClassifyOutput cls;
  ClassifyStats cst;
  classify_general(cin, cls, cst, threads);
  parallel_release(killed_boxes, threads);
  st.groups = cst.intra_groups;
  st.rays = cst.rays;
  st.explicit_rays = cst.explicit_rays;
  st.covered_groups = cst.covered_groups;
  st.killed_groups = cst.killed_groups;
  st.mixed_groups = cst.mixed_groups;
  st.carried_groups = cst.carried_groups;
  lap_us(st.us_classify);

  // 6. output triangles (canonical point ids), T-junctions split
  struct OT {
    int32_t v[3];
    int axis;
    int32_t face;  // the input triangle it lies in
    bool whole;    // the input triangle output whole, touched by no other surface: no point
                   // lies inside its edges (touched_by_other)
  };
  std::vector<OT> out;
  // pseudo-intersections dropped as in the ordinary output (the points it keeps on face
  // edges may differ between neighbours here; the T-junction split below makes them agree)
  std::vector<std::vector<std::array<int32_t, 3>>> ftris;
  OutputStats ost;
  prune_faces(soup, pts, tess_of, tess, cls, ftris, ost, threads, &plane_collinear);
  st.pseudo_pieces = ost.pseudo_pieces;
  st.retessellated_faces = ost.retessellated_faces;
  for (int32_t t = 0; t < nt; ++t) {
    int32_t ti = tess_of[t];
    if (ti < 0) {
      int8_t d = cls.face_decision[t];
      if (d == kDiscard) continue;
      const int32_t* v = soup.tv(t);
      int k = dominant_axis(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]));
      out.push_back({{canon[v[0]], canon[d == kKeep ? v[1] : v[2]], canon[d == kKeep ? v[2] : v[1]]}, k, t,
                     !touched_by_other[t]});
      continue;
    }
    for (const auto& v : ftris[ti])
      out.push_back({{canon[v[0]], canon[v[1]], canon[v[2]]}, tess[ti].axis, t, false});
  }
  // (the tessellations and their decisions are in `out` now: freed before the split's own)
  parallel_release(tess, threads);
  parallel_release(ftris, threads);
  parallel_release(cls.sub_decision, threads);
  // (returned to the system only when it is much: trimming costs milliseconds, and the pages
  // it returns fault in again for the split below)
  if (out.size() > kTrimAfterTriangles) return_free_memory();
  // T-junctions: a point of the output strictly inside an edge of a triangle that is not
  // whole splits it. Two kinds of points do:
  // - Ends of edges along it. The unsplit output is geometrically closed (the boundary of the
  //   exact result), so along any line its triangle edges running one way cover every stretch
  //   as often as those running the other way. The edges {a, b} whose own records balance
  //   (a -> b as often as b -> a) need no such point: taken out, what remains still balances
  //   stretch by stretch. Every remaining ("open") edge ends at an open end; split at the open
  //   ends strictly inside it, each becomes pieces between consecutive open ends on its line,
  //   and those balance exactly. So open edges are searched for open ends (lattice-like CAD
  //   scenes: a few in ten of the edges, and of the output's points).
  // - Input vertices touching an edge (a cone's apex on a box's edge): no edge of theirs runs
  //   along it, but the output is conforming there (the apex a shared vertex, not a point
  //   inside another triangle's edge, so a later self-intersection test sees an adjacency).
  //   Such a vertex lies on the triangle the edge is on, in a pair that meets: the edges on
  //   triangles with vertices perhaps touching them (touched_face, step 1) are searched for
  //   those vertices (touching_vertex).
  // (A corner of whole triangles only is a vertex r of a primitive R touched by no other
  // surface there; inside an edge on a face f, r would lie on f, which is R's only at f's own
  // corners, which no edge holds inside, so f is another primitive's, touching the triangles
  // at r. So an edge with such an end has only whole triangles' records, and they balance:
  // whole triangles' edges count only where both ends are corners of other triangles too.)
  std::vector<uint8_t> cut_corner(static_cast<size_t>(pts.size()), 0);
  for (const OT& o : out)
    if (!o.whole)
      for (int e = 0; e < 3; ++e) cut_corner[o.v[e]] = 1;
  auto face_touched = [&](int32_t f) { return touched_face[f] || self_touching[soup.tri_prim[f]]; };
  struct ERecord {
    int32_t a, b;  // a < b
    int32_t axis;  // the triangle's projection axis; 3: a whole triangle
    int32_t dir;   // +1: the triangle runs a -> b, -1: b -> a
    bool touched;  // on a triangle with vertices perhaps touching it (face_touched)
  };
  std::vector<ERecord> records;
  records.reserve(3 * out.size());
  for (const OT& o : out) {
    const bool on_touched = !o.whole && face_touched(o.face);
    for (int e = 0; e < 3; ++e) {
      const int32_t u = o.v[e], v = o.v[(e + 1) % 3];
      if (o.whole && !(cut_corner[u] && cut_corner[v])) continue;
      records.push_back({std::min(u, v), std::max(u, v), o.whole ? 3 : o.axis, u < v ? 1 : -1, on_touched});
    }
  }
  parallel_sort(records, threads, [](const ERecord& x, const ERecord& y) {
    return std::tie(x.a, x.b, x.axis) < std::tie(y.a, y.b, y.axis);
  });
  // the edges searched: open ones, and those on touched triangles (axis: the smallest of the
  // records' that are not whole)
  struct OEdge {
    int32_t a, b, axis;  // a < b
    bool open, touched;
  };
  std::vector<OEdge> edges;
  for (size_t i = 0; i < records.size();) {
    size_t j = i;
    int32_t net = 0;
    bool on_touched = false;
    for (; j < records.size() && records[j].a == records[i].a && records[j].b == records[i].b; ++j) {
      net += records[j].dir;
      on_touched = on_touched || records[j].touched;
    }
    if (records[i].axis < 3 && (net || on_touched))
      edges.push_back({records[i].a, records[i].b, records[i].axis, net != 0, on_touched});
    i = j;
  }
  release(records);
  // the candidates: the open edges' ends, and the vertices perhaps touching (by their
  // canonical ids: a vertex may be named by an equal one of another primitive)
  std::vector<int32_t> open_ends, vertices;
  for (const OEdge& e : edges)
    if (e.open) open_ends.insert(open_ends.end(), {e.a, e.b});
  for (int32_t q = 0; q < soup.n_prims; ++q)
    for (int32_t v = soup.prim_vbegin[q]; v < soup.prim_vbegin[q + 1]; ++v)
      if ((touching_vertex[v] || self_touching[q]) && cut_corner[canon[v]]) vertices.push_back(canon[v]);
  for (auto* ids : {&open_ends, &vertices}) {
    std::sort(ids->begin(), ids->end());
    ids->erase(std::unique(ids->begin(), ids->end()), ids->end());
  }
  release(cut_corner);
  release(touched_face);
  release(touching_vertex);
  // (BVHs over the points' boxes: the candidates of an edge are the points in its box, which
  // a sort along one axis cannot isolate in lattice-like CAD scenes)
  struct Candidates {
    std::vector<int32_t> id;
    std::vector<Box> box;
    Bvh bvh;
  };
  auto candidates = [&](std::vector<int32_t>& ids) {
    Candidates c;
    c.id = std::move(ids);
    c.box.resize(c.id.size());
    for (size_t i = 0; i < c.id.size(); ++i) c.box[i] = pts.box_any(c.id[i]);
    c.bvh.build(c.box, 0, static_cast<int32_t>(c.id.size()), threads);
    return c;
  };
  const Candidates at_open = candidates(open_ends), at_vertex = candidates(vertices);
  // The points strictly inside each edge, searched once per edge (both triangles of an edge
  // need the same points: the test is in 3D, its axis only orders the projections tried)
  std::vector<std::vector<int32_t>> inside(edges.size());
  parallel_for(static_cast<int64_t>(edges.size()), threads, [&](int64_t i) {
    const int32_t p = edges[i].a, q = edges[i].b;
    const Box pb = pts.box_any(p), qb = pts.box_any(q);
    Box eb = pb;
    eb.add(qb);
    // (a point the ball filter puts off the line, in the edge's face's projection, is not
    // inside it: most candidates in a long sliver's box, decided without the point table. A
    // point on both planes of the edge's line, by construction, is on the line, so the exact
    // zeros of orient2d in all three projections are not needed for it; the line's planes are
    // looked up for the points the filter leaves only.)
    const int k = edges[i].axis;
    const Ball2 bp = box_ball(pb, k), bq = box_ball(qb, k);
    int32_t line[2];
    int named = -1;  // not looked up yet
    auto search = [&](const Candidates& c) {
      c.bvh.query_box(eb, [&](int32_t u) {
        const int32_t r = c.id[u];
        if (r == p || r == q || !c.box[u].overlaps(eb)) return;
        if (orient2d_ball_filter(bp, bq, box_ball(c.box[u], k)) != kUncertain) return;
        if (named < 0) named = planes.common_line(p, q, line);
        const bool on_line = named == 1 && planes.on_plane(r, line[0]) && planes.on_plane(r, line[1]);
        if (on_line ? between_on_line(pts, p, q, r) : inside_segment(pts, p, q, r, edges[i].axis))
          inside[i].push_back(r);
      });
    };
    if (edges[i].touched) search(at_vertex);
    if (edges[i].open) search(at_open);  // (a point found twice: made unique below)
  }, 64);
  std::vector<std::vector<std::array<int32_t, 3>>> split(out.size());
  std::vector<int64_t> nsplit(out.size(), 0);
  parallel_for(static_cast<int64_t>(out.size()), threads, [&](int64_t oi) {
    const OT& o = out[oi];
    if (o.whole) return;
    std::vector<int32_t> on;
    for (int e = 0; e < 3; ++e) {
      auto [a, b] = std::minmax(o.v[e], o.v[(e + 1) % 3]);
      auto it = std::lower_bound(edges.begin(), edges.end(), OEdge{a, b, 0, false, false}, [](const OEdge& x, const OEdge& y) {
        return std::tie(x.a, x.b) < std::tie(y.a, y.b);
      });
      if (it == edges.end() || it->a != a || it->b != b) continue;  // not searched: no point
      const auto& in_edge = inside[it - edges.begin()];
      on.insert(on.end(), in_edge.begin(), in_edge.end());
    }
    if (on.empty()) return;
    nsplit[oi] = 1;
    TessInput in;
    in.axis = o.axis;
    in.face = o.face;
    in.collinear = &plane_collinear;
    for (int e = 0; e < 3; ++e) in.corner[e] = o.v[e];
    std::sort(on.begin(), on.end());
    on.erase(std::unique(on.begin(), on.end()), on.end());
    in.points = on;
    std::vector<SubTri> sub;
    tessellate_face(pts, in, sub);
    for (const SubTri& s : sub) split[oi].push_back({s.v[0], s.v[1], s.v[2]});
  }, 16);
  VertexWriter vw(pts, V, F);
  for (size_t oi = 0; oi < out.size(); ++oi) {
    st.tjunction_splits += nsplit[oi];
    if (!nsplit[oi]) {
      vw.tri(out[oi].v[0], out[oi].v[1], out[oi].v[2]);
      continue;
    }
    for (const auto& tr : split[oi]) vw.tri(tr[0], tr[1], tr[2]);
  }
  lap_us(st.us_output);
  parallel_release(split, threads);
}

}  // namespace ncsg
