#include "equivalent.hpp"

#include <gmpxx.h>

#include <algorithm>
#include <array>
#include <stdexcept>

#include "parallel.hpp"
#include "predicates.hpp"
#include "validate.hpp"

namespace ncsg {

namespace {

struct P2 {
  mpq_class x, y;
};

P2 proj(int k, const double* p) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  return P2{mpq_class(p[i]), mpq_class(p[j])};
}

mpq_class cross(const P2& a, const P2& b, const P2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

mpq_class area2(const std::vector<P2>& poly) {
  mpq_class s = 0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const P2& a = poly[i];
    const P2& b = poly[(i + 1) % n];
    s += a.x * b.y - a.y * b.x;
  }
  return s;
}

// Clip the counter-clockwise convex polygon poly by the half-plane left of (a, b).
void clip(std::vector<P2>& poly, const P2& a, const P2& b) {
  std::vector<P2> out;
  size_t n = poly.size();
  if (!n) return;
  std::vector<mpq_class> s(n);
  for (size_t i = 0; i < n; ++i) s[i] = cross(a, b, poly[i]);
  for (size_t i = 0; i < n; ++i) {
    size_t j = (i + 1) % n;
    int si = sgn(s[i]), sj = sgn(s[j]);
    if (si >= 0) out.push_back(poly[i]);
    if ((si > 0 && sj < 0) || (si < 0 && sj > 0)) {
      mpq_class t = s[i] / (s[i] - s[j]);
      out.push_back(P2{poly[i].x + t * (poly[j].x - poly[i].x), poly[i].y + t * (poly[j].y - poly[i].y)});
    }
  }
  poly.swap(out);
}

Box prim_tri_box(const Soup& soup, int32_t p) {
  Box b = Box::empty();
  for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t) b.add(soup.tri_box[t]);
  return b;
}

bool box_equal(const Box& a, const Box& b) {
  for (int k = 0; k < 3; ++k)
    if (a.lo[k] != b.lo[k] || a.hi[k] != b.hi[k]) return false;
  return true;
}

// A triangle as its three corners' coordinates, rotated so that the lexicographically
// smallest corner comes first: two triangles have the same key iff they have the same
// corners in the same cyclic order (the same oriented triangle), whatever their vertex
// indices or their place in the mesh.
using TriKey = std::array<double, 9>;

TriKey tri_key(const Soup& soup, int32_t t, bool reversed) {
  const int32_t* c = soup.tv(t);
  std::array<std::array<double, 3>, 3> v;
  for (int i = 0; i < 3; ++i) {
    const double* x = soup.vp(c[reversed ? 2 - i : i]);
    v[i] = {x[0], x[1], x[2]};
  }
  int first = 0;
  for (int i = 1; i < 3; ++i)
    if (v[i] < v[first]) first = i;
  TriKey k;
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) k[3 * i + a] = v[(first + i) % 3][a];
  return k;
}

// The sorted keys of q's triangles (reversed: of q's triangles turned over): the exact-match
// test before any clipping.
std::vector<TriKey> sorted_keys(const Soup& soup, int32_t q, bool reversed = false) {
  std::vector<TriKey> keys;
  keys.reserve(soup.prim_tbegin[q + 1] - soup.prim_tbegin[q]);
  for (int32_t t = soup.prim_tbegin[q]; t < soup.prim_tbegin[q + 1]; ++t)
    keys.push_back(tri_key(soup, t, reversed));
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Every triangle of p covered by coplanar triangles of q: 1 all same orientation, -1 all
// opposite, 0 otherwise.
//
// A triangle of p that q also has (the same corners: tri_key) is covered by it alone, with
// that orientation: q's coplanar triangles have disjoint interiors, so no other triangle of
// q overlaps it in area. This decides, without rational arithmetic, every triangle of a copy
// whose triangles were reordered or renumbered; the exact area test below is for the rest
// (another triangulation of the same surface).
int covered(const Soup& soup, const Bvh& bq, const std::vector<TriKey>& q_keys, int32_t p) {
  // q has triangle t itself (1), turned over (-1), or not (0)
  auto known_orientation = [&](int32_t t) {
    if (std::binary_search(q_keys.begin(), q_keys.end(), tri_key(soup, t, false))) return 1;
    if (std::binary_search(q_keys.begin(), q_keys.end(), tri_key(soup, t, true))) return -1;
    return 0;
  };
  // u's corners lie on t's plane (exact)
  auto coplanar = [&](int32_t t, int32_t u) {
    const int32_t *c = soup.tv(t), *d = soup.tv(u);
    for (int i = 0; i < 3; ++i)
      if (orient3d(soup.vp(c[0]), soup.vp(c[1]), soup.vp(c[2]), soup.vp(d[i])) != 0) return false;
    return true;
  };
  // (first a necessary condition without rational arithmetic: every triangle of p that q
  // does not have has a coplanar triangle of q in its box; primitives with equal boxes that
  // differ, such as a cube and the cube turned by 90 - a degrees about an axis, mostly fail
  // here)
  for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t) {
    if (known_orientation(t) != 0) continue;
    bool found = false;
    bq.query_box(soup.tri_box[t], [&](int32_t u) { found = found || coplanar(t, u); });
    if (!found) return 0;
  }
  int orient = 0;
  for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t) {
    const int known = known_orientation(t);
    if (known != 0) {
      if (orient != 0 && known != orient) return 0;
      orient = known;
      continue;
    }
    const int32_t* c = soup.tv(t);
    const double* A[3] = {soup.vp(c[0]), soup.vp(c[1]), soup.vp(c[2])};
    int k = dominant_axis(A[0], A[1], A[2]);
    int st = orient2d_axis(k, A[0], A[1], A[2]);
    if (st == 0) return 0;  // not expected (zero-area triangles are dropped)
    std::vector<P2> T = {proj(k, A[0]), proj(k, A[1]), proj(k, A[2])};
    if (st < 0) std::swap(T[1], T[2]);
    mpq_class total = area2(T);
    mpq_class same = 0, opp = 0;
    bool fail = false;
    bq.query_box(soup.tri_box[t], [&](int32_t u) {
      if (fail || !coplanar(t, u)) return;
      const int32_t* d = soup.tv(u);
      const double* B[3] = {soup.vp(d[0]), soup.vp(d[1]), soup.vp(d[2])};
      int su = orient2d_axis(k, B[0], B[1], B[2]);
      if (su == 0) return;
      std::vector<P2> Q = {proj(k, B[0]), proj(k, B[1]), proj(k, B[2])};
      if (su < 0) std::swap(Q[1], Q[2]);
      std::vector<P2> poly = T;
      for (int i = 0; i < 3 && !poly.empty(); ++i) clip(poly, Q[i], Q[(i + 1) % 3]);
      if (poly.size() < 3) return;
      mpq_class a = area2(poly);
      if (sgn(a) == 0) return;
      if (su == st) same += a; else opp += a;
      if (sgn(same) != 0 && sgn(opp) != 0) fail = true;  // mixed orientations
    });
    if (fail) return 0;
    int o;
    if (same == total && sgn(opp) == 0) o = 1;
    else if (opp == total && sgn(same) == 0) o = -1;
    else return 0;
    if (orient != 0 && o != orient) return 0;
    orient = o;
  }
  return orient;
}

// The sorted triangle keys of each primitive, made once when first needed (a primitive is
// compared with every other one of its bounding box).
class KeyCache {
 public:
  explicit KeyCache(const Soup& soup) : soup_(soup), keys_(soup.n_prims), made_(soup.n_prims, 0) {}
  const std::vector<TriKey>& of(int32_t p) {
    if (!made_[p]) make(p);
    return keys_[p];
  }
  // (before threads share the cache: `of` then only reads)
  void make(int32_t p) {
    keys_[p] = sorted_keys(soup_, p);
    made_[p] = 1;
  }

 private:
  const Soup& soup_;
  std::vector<std::vector<TriKey>> keys_;
  std::vector<uint8_t> made_;
};

// A directed edge of a flat patch's boundary (plane_id: the triangle across it lies in another
// patch, or there is none): its ends' coordinates, and its triangle (for the plane).
struct PatchEdge {
  std::array<double, 6> ends;
  int32_t tri;
  bool operator<(const PatchEdge& o) const { return ends != o.ends ? ends < o.ends : tri < o.tri; }
};

// Primitive p's patch boundary edges, sorted (reversed: of p's triangles turned over).
std::vector<PatchEdge> patch_boundary(const Soup& soup, int32_t p, bool reversed) {
  std::vector<PatchEdge> out;
  for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t)
    for (int e = 0; e < 3; ++e) {
      const int32_t s = 3 * t + e, a = soup.adj[s];
      if (a >= 0 && soup.fan_next[s] == a && soup.fan_next[a] == s && soup.plane_id[a / 3] == soup.plane_id[t])
        continue;  // inside a patch
      const double* u = soup.vp(soup.T[s]);
      const double* w = soup.vp(soup.T[3 * t + (e + 1) % 3]);
      if (reversed) std::swap(u, w);
      out.push_back({{u[0], u[1], u[2], w[0], w[1], w[2]}, t});
    }
  std::sort(out.begin(), out.end());
  return out;
}

// Before any rational arithmetic: 1 (-1) when q's patch boundaries are p's (reversed), edge for
// edge, each on the same plane; 0: not shown so (the area test decides). The triangles of a
// surface in one plane form a 2-chain whose boundary is the sum of its patches' boundary edges
// there (the edges inside a patch cancel); a 2-chain in a plane is fixed by its boundary, so
// equal boundaries in every plane mean the same oriented surface, whatever the patches'
// triangulations (a box with its faces' other diagonals, a fan), and `covered` would find it so.
// A boundary edge split in two on one surface only (another vertex on it) is left to the area
// test.
int same_patch_boundaries(const Soup& soup, const std::vector<PatchEdge>& bp, int32_t q) {
  for (const bool reversed : {false, true}) {
    const std::vector<PatchEdge> bq = patch_boundary(soup, q, reversed);
    if (bq.size() != bp.size()) return 0;
    bool same = true;
    for (size_t i = 0; i < bp.size() && same; ++i) {
      if (bp[i].ends != bq[i].ends) {
        same = false;
        break;
      }
      const int32_t *c = soup.tv(bp[i].tri), *d = soup.tv(bq[i].tri);
      for (int j = 0; j < 3 && same; ++j)
        same = orient3d(soup.vp(c[0]), soup.vp(c[1]), soup.vp(c[2]), soup.vp(d[j])) == 0;
    }
    if (same) return reversed ? -1 : 1;
  }
  return 0;
}

// 0: not the same surface, 1: the same surface with the same orientation, -1: opposite.
// p and q have exactly equal bounding boxes (detect_equivalent groups them so). either_self:
// p or q self-intersects, so only exact copies of the triangles count (equivalent.hpp).
int same_surface(const Soup& soup, const std::vector<Bvh>& bvhs, KeyCache& keys, int32_t p,
                 int32_t q, bool either_self, int64_t* boundary_matches) {
  int32_t np = soup.prim_tbegin[p + 1] - soup.prim_tbegin[p];
  if (np == 0 || soup.prim_tbegin[q + 1] - soup.prim_tbegin[q] == 0) return 0;
  if (either_self) {
    if (soup.prim_tbegin[q + 1] - soup.prim_tbegin[q] != np) return 0;
    if (keys.of(p) == keys.of(q)) return 1;
    // q is p turned over: its winding number is -w_p, and with the other inside-out flag it
    // denotes {-w_p >= 1} or {-w_p >= 0}, the integers outside p's {w_p >= 0} or {w_p >= 1}
    if (soup.inside_out[p] != soup.inside_out[q] && keys.of(p) == sorted_keys(soup, q, true))
      return -1;
    return 0;
  }
  const int by_boundary = same_patch_boundaries(soup, patch_boundary(soup, p, false), q);
  if (by_boundary != 0) {
    ++*boundary_matches;
    return by_boundary;
  }
  int a = covered(soup, bvhs[q], keys.of(q), p);
  if (a == 0) return 0;
  int b = covered(soup, bvhs[p], keys.of(p), q);
  return a == b ? a : 0;
}

}  // namespace

void detect_equivalent(const Soup& soup, const std::vector<Bvh>& bvhs,
                       const std::vector<uint8_t>& self_intersecting, EquivalentMap& m,
                       int threads) {
  int n = soup.n_prims;
  m.rep.resize(n);
  m.flip.assign(n, 0);
  for (int q = 0; q < n; ++q) m.rep[q] = q;
  std::vector<Box> boxes(n);
  for (int p = 0; p < n; ++p) boxes[p] = prim_tri_box(soup, p);
  auto self = [&](int32_t p) { return !self_intersecting.empty() && self_intersecting[p]; };
  // only primitives with exactly equal boxes can have the same surface: group them by box
  auto key = [&](int p) {
    const Box& b = boxes[p];
    return std::array<double, 6>{b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]};
  };
  std::vector<int32_t> order(n);
  for (int p = 0; p < n; ++p) order[p] = p;
  KeyCache keys(soup);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  // the groups [i, j) of order with equal boxes and two primitives or more, their keys made
  std::vector<std::pair<int, int>> groups;
  for (int i = 0, j; i < n; i = j) {
    j = i + 1;
    while (j < n && box_equal(boxes[order[i]], boxes[order[j]])) ++j;
    if (j - i > 1) groups.push_back({i, j});
  }
  std::vector<int32_t> compared;
  for (auto [i, j] : groups) compared.insert(compared.end(), order.begin() + i, order.begin() + j);
  parallel_for(static_cast<int64_t>(compared.size()), threads,
               [&](int64_t x) { keys.make(compared[x]); });
  // (a group writes the representatives of its own primitives only)
  std::vector<int64_t> eq(groups.size(), 0), comp(groups.size(), 0), by_boundary(groups.size(), 0);
  parallel_for(static_cast<int64_t>(groups.size()), threads, [&](int64_t gi) {
    auto [i, j] = groups[gi];
    for (int y = i + 1; y < j; ++y) {
      int32_t q = order[y];
      for (int x = i; x < y; ++x) {
        int32_t p = order[x];
        if (m.rep[p] != p) continue;
        int s = same_surface(soup, bvhs, keys, p, q, self(p) || self(q), &by_boundary[gi]);
        if (s == 0) continue;
        m.rep[q] = p;
        m.flip[q] = s < 0;
        if (s > 0) ++eq[gi]; else ++comp[gi];
        break;
      }
    }
  }, 1);
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    m.equivalent += eq[gi];
    m.complementary += comp[gi];
    m.by_boundary += by_boundary[gi];
  }
}

void apply_equivalent(const EquivalentMap& m, std::vector<int32_t>& keep,
                      std::vector<std::pair<int32_t, int64_t>>& ops) {
  int n = static_cast<int>(m.rep.size());
  std::vector<int32_t> newid(n, -1);
  keep.clear();
  for (int p = 0; p < n; ++p)
    if (m.rep[p] == p) {
      newid[p] = static_cast<int32_t>(keep.size());
      keep.push_back(p);
    }
  std::vector<std::pair<int32_t, int64_t>> out;
  out.reserve(ops.size());
  for (auto& o : ops) {
    if (o.first == 0 && o.second >= 0 && o.second < n) {
      int32_t q = static_cast<int32_t>(o.second);
      out.push_back({0, newid[m.rep[q]]});
      if (m.flip[q]) out.push_back({4, 0});
    } else {
      out.push_back(o);
    }
  }
  ops.swap(out);
}

}  // namespace ncsg

namespace ncsg {

namespace {

// selfx found on old, renumbered for its primitives keep (in order) rebuilt as soup: a
// primitive's triangles keep their order (build_soup handles each primitive alone), so a
// triangle moves by its primitive's new first triangle; pairs of primitives merged away go.
void renumber_self_intersections(const Soup& old, const Soup& soup,
                                 const std::vector<int32_t>& keep, SelfIntersections& selfx) {
  if (selfx.prim.empty()) return;
  std::vector<int32_t> newid(old.n_prims, -1);
  std::vector<uint8_t> prim(keep.size(), 0);
  for (size_t i = 0; i < keep.size(); ++i) {
    int32_t p = keep[i];
    newid[p] = static_cast<int32_t>(i);
    prim[i] = selfx.prim[p];
    if (old.prim_tbegin[p + 1] - old.prim_tbegin[p] != soup.prim_tbegin[i + 1] - soup.prim_tbegin[i])
      throw std::logic_error("merge_equivalent: " + old.who(p) + " has another triangle count "
                             "after the rebuild");
  }
  auto moved = [&](int32_t t) {
    int32_t p = old.tri_prim[t], i = newid[p];
    return i < 0 ? -1 : t - old.prim_tbegin[p] + soup.prim_tbegin[i];
  };
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (const auto& [x, y] : selfx.pairs) {
    int32_t a = moved(x), b = moved(y);
    if (a >= 0 && b >= 0) pairs.push_back({a, b});
  }
  selfx.prim.swap(prim);
  selfx.pairs.swap(pairs);
}

}  // namespace

bool merge_equivalent(const std::vector<PrimInput>& prims,
                      const std::vector<std::pair<int32_t, int64_t>>& ops, Soup& soup,
                      std::vector<Bvh>& bvhs, SelfIntersections& selfx, int threads,
                      EquivalentMap& m, std::vector<std::pair<int32_t, int64_t>>& ops_out) {
  if (soup.n_prims < 2) return false;
  detect_equivalent(soup, bvhs, selfx.prim, m, threads);
  if (!m.any()) return false;
  std::vector<int32_t> keep;
  ops_out = ops;
  apply_equivalent(m, keep, ops_out);
  std::vector<PrimInput> sub;
  sub.reserve(keep.size());
  for (int32_t p : keep) sub.push_back(prims[p]);
  Soup s2;
  build_soup(sub, s2, threads);
  renumber_self_intersections(soup, s2, keep, selfx);
  soup = std::move(s2);
  bvhs.clear();
  build_bvhs(soup, bvhs, threads);
  return true;
}

}  // namespace ncsg
