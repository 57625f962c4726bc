#include "validate.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <climits>
#include <cstdint>
#include <sstream>

#include "parallel.hpp"
#include "predicates.hpp"
#include "tritri.hpp"

namespace ncsg {

void build_bvhs(const Soup& soup, std::vector<Bvh>& bvhs, int threads) {
  bvhs.assign(soup.n_prims, Bvh());
  // (many small primitives in parallel; a large one sorts and splits in parallel inside)
  parallel_for(soup.n_prims, threads, [&](int64_t p) {
    bvhs[p].build(soup.tri_box, soup.prim_tbegin[p], soup.prim_tbegin[p + 1], threads);
  });
}

namespace {

// Quadrant (0..3) of the direction x - v in the projection dropping coordinate k, half-open
// ([0, pi/2) is 0, ...), mirrored when flip; -1 when x projects onto v. Exact (comparisons).
int quadrant(int k, const double* v, const double* x, bool flip) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  int dx = (x[i] > v[i]) - (x[i] < v[i]), dy = (x[j] > v[j]) - (x[j] < v[j]);
  if (flip) dy = -dy;
  if (dx > 0 && dy >= 0) return 0;
  if (dx <= 0 && dy > 0) return 1;
  if (dx < 0 && dy <= 0) return 2;
  if (dx >= 0 && dy < 0) return 3;
  return -1;
}

// Is the umbrella of vertex v (the triangles around it) certified to be a
// height field over one coordinate plane? Then two of its triangles sharing only that vertex
// meet only there, with no predicate per pair. Certificate: the triangles around v form one
// cycle through the adjacency (every incident triangle), each projects (dropping coordinate
// k) to a triangle of one strict orientation (orient2d, non-degenerate: the filter decides),
// and the projected wedges at v wind exactly once around it (counted exactly by half-open
// quadrants: a wedge of angle in (0, pi) crosses 0, 1 or 2 quadrant boundaries, so its step is
// (q_end - q_start) mod 4; the steps sum to 4 times the winding number). Wedges of positive
// angle winding once tile the plane, so non-consecutive ones (the triangles sharing only v)
// meet only at v's projection, and a non-degenerate projection is injective on a triangle.
// slot: 3 * triangle + corner of one incident triangle; deg: the number of incident
// triangles; wedges: scratch.
bool umbrella_certified(const Soup& s, int32_t v, int32_t slot, int32_t deg,
                        std::vector<std::pair<int32_t, int32_t>>& wedges) {
  if (deg < 3) return false;
  wedges.clear();  // (x, y) of (v, x, y), in cycle order
  int32_t t = slot / 3, c = slot % 3;
  const int32_t t0 = t;
  for (int32_t step = 0; step < deg; ++step) {
    int32_t x = s.T[3 * t + (c + 1) % 3], y = s.T[3 * t + (c + 2) % 3];
    if (!wedges.empty() && wedges.back().second != x) return false;
    wedges.push_back({x, y});
    int32_t a = s.adj[3 * t + (c + 2) % 3];  // across edge y -> v
    if (a < 0) return false;
    t = a / 3;
    c = -1;
    for (int k = 0; k < 3; ++k)
      if (s.T[3 * t + k] == v) c = k;
    if (c < 0) return false;
  }
  if (t != t0 || static_cast<int32_t>(wedges.size()) != deg ||
      wedges.back().second != wedges.front().first)
    return false;
  const double* pv = s.vp(v);
  int k0 = dominant_axis(pv, s.vp(wedges[0].first), s.vp(wedges[0].second));
  for (int kk = 0; kk < 3; ++kk) {
    int k = (k0 + kk) % 3;
    int sgn = 0;
    bool good = true;
    int i2 = (k + 1) % 3, j2 = (k + 2) % 3;
    auto same2 = [&](const double* p, const double* q) { return p[i2] == q[i2] && p[j2] == q[j2]; };
    for (auto& w : wedges) {
      const double *px = s.vp(w.first), *py = s.vp(w.second);
      if (same2(pv, px) || same2(pv, py) || same2(px, py)) {  // degenerate projection
        good = false;
        break;
      }
      int o = orient2d_axis(k, pv, px, py);
      if (o == 0 || (sgn != 0 && o != sgn)) {
        good = false;
        break;
      }
      sgn = o;
    }
    if (!good) continue;
    int total = 0;
    for (auto& w : wedges) {
      int qa = quadrant(k, pv, s.vp(w.first), sgn < 0), qb = quadrant(k, pv, s.vp(w.second), sgn < 0);
      if (qa < 0 || qb < 0) {
        good = false;
        break;
      }
      total += (qb - qa + 4) % 4;
    }
    if (good && total == 4) return true;
  }
  return false;
}

// Is primitive p free of self-intersections by one certificate for the whole mesh, with no
// pair tested? Most CSG primitives (spheres, boxes, cylinders, cones, their affine images) are
// star-shaped about their centre. Certificate: every edge of p is manifold and joins two of
// its triangles with opposite directions; a point c (the box centre, else the mean vertex)
// lies strictly on one side of every triangle's plane, the same side for all; and a ray from
// c through the interior of one triangle's cone meets the interior of exactly one triangle's
// cone, and no cone's boundary. Then the central projection from c onto the unit sphere maps
// every triangle injectively with one orientation, and across each edge the two triangles
// fall on opposite sides of the edge's great circle: on the closed surface glued along the
// adjacency it is a branched covering, each component of degree >= 1 (its image is open and
// compact). The ray counts the total degree: 1, so there is one component, no branch point,
// and the projection is a homeomorphism onto the sphere. Two points of the surface are then
// never on one ray from c, so never at one place: triangles meet only where the adjacency
// says (shared edges and vertices). Exact (orient3d on doubles in the filters' range); false
// whenever unsure, and the pairs are then tested one by one.
bool star_certified(const Soup& s, int32_t p) {
  const int32_t t0 = s.prim_tbegin[p], t1 = s.prim_tbegin[p + 1];
  if (t1 - t0 < 4) return false;
  // (build_soup checked the mesh closed and oriented: a partner runs the edge the other way)
  for (int32_t i = 3 * t0; i < 3 * t1; ++i)
    if (s.adj[i] < 0 || s.fan_next[i] != s.adj[i]) return false;  // next to a dropped sliver; non-manifold
  // the centre: strictly on one side of every triangle's plane
  auto sees_all = [&](const double* c, int& side) {
    side = 0;
    for (int32_t t = t0; t < t1; ++t) {
      const int32_t* v = s.tv(t);
      const int o = orient3d(s.vp(v[0]), s.vp(v[1]), s.vp(v[2]), c);
      if (o == 0 || (side != 0 && o != side)) return false;
      side = o;
    }
    return true;
  };
  double c[3];
  int side = 0;
  const Box& b = s.prim_box[p];
  for (int k = 0; k < 3; ++k) c[k] = b.lo[k] + 0.5 * (b.hi[k] - b.lo[k]);
  if (!in_filter_range(c) || !sees_all(c, side)) {
    double sum[3] = {0, 0, 0};
    for (int32_t t = t0; t < t1; ++t)  // (the corners' mean: a vertex counts once per corner)
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) sum[k] += s.vp(s.tv(t)[i])[k];
    for (int k = 0; k < 3; ++k) c[k] = sum[k] / (3.0 * (t1 - t0));
    if (!in_filter_range(c) || !sees_all(c, side)) return false;
  }
  // the ray from c through q, the centroid of one of the first few triangles: the number of
  // triangles whose cone from c it passes through (all three edge signs those of a cone
  // holding the ray); none may hold it on its boundary
  for (int32_t r = t0; r < std::min(t1, t0 + 4); ++r) {
    double q[3];
    const int32_t* rv = s.tv(r);
    for (int k = 0; k < 3; ++k) q[k] = (s.vp(rv[0])[k] + s.vp(rv[1])[k] + s.vp(rv[2])[k]) / 3.0;
    if (!in_filter_range(q)) continue;
    int fwd = 0;  // the edge sign of a cone holding the ray (r's, when q is inside its cone)
    {
      int o[3];
      for (int i = 0; i < 3; ++i) o[i] = orient3d(c, q, s.vp(rv[i]), s.vp(rv[(i + 1) % 3]));
      if (o[0] == 0 || o[0] != o[1] || o[1] != o[2]) continue;
      fwd = o[0];
    }
    int64_t hits = 0;
    bool clean = true;
    for (int32_t t = t0; t < t1 && clean && hits <= 1; ++t) {
      const int32_t* v = s.tv(t);
      bool any_zero = false, against = false;
      for (int i = 0; i < 3 && !against; ++i) {
        const int o = orient3d(c, q, s.vp(v[i]), s.vp(v[(i + 1) % 3]));
        if (o == 0) any_zero = true;
        else if (o != fwd) against = true;
      }
      if (against) continue;  // the ray misses this cone (or runs through it backwards)
      if (any_zero) clean = false;
      else ++hits;
    }
    if (clean) return hits == 1;
  }
  return false;
}

// Per vertex (global ids): is its umbrella certified (umbrella_certified)?
// skip: per primitive, certified already (star_certified): its vertices are not looked at.
void certify_umbrellas(const Soup& s, const std::vector<uint8_t>& skip, int threads,
                       std::vector<uint8_t>& cert) {
  const int32_t nv = s.n_verts();
  std::vector<int32_t> deg(nv, 0), first(nv, -1);
  for (int32_t t = 0; t < s.n_tris(); ++t)
    for (int c = 0; c < 3; ++c) {
      int32_t v = s.T[3 * t + c];
      if (deg[v]++ == 0) first[v] = 3 * t + c;
    }
  cert.assign(nv, 0);
  const int64_t chunk = 1024;
  parallel_for((nv + chunk - 1) / chunk, threads, [&](int64_t ci) {
    std::vector<std::pair<int32_t, int32_t>> wedges;
    int32_t e = static_cast<int32_t>(std::min<int64_t>(nv, (ci + 1) * chunk));
    for (int32_t v = static_cast<int32_t>(ci * chunk); v < e; ++v)
      if (first[v] >= 0 && !skip[s.tri_prim[first[v] / 3]])
        cert[v] = umbrella_certified(s, v, first[v], deg[v], wedges);
  });
}

// The triangles of one flat patch (plane_id) around vertex v (slots 3t + corner of v, at
// least 3): are two of them sharing only v certified to meet only there? Certificate: their
// wedges (x, y) at v form one chain through shared edges v-y = v-x' (each x and each y once),
// open or closed, project (dropping the patch's dominant coordinate) with one strict
// orientation, and, counted by half-open quadrants as in umbrella_certified, an open chain
// crosses at most 3 quadrant boundaries (so it spans less than a full turn) and a closed one
// exactly 4. The wedges, each of angle in (0, pi), then follow each other around v without
// overlapping, and the coplanar triangles in them meet only at v where not consecutive. A cap
// of an extruded polygon is such a fan, from one rim vertex, whose umbrella also holds the
// sides (not a height field): its slivers were otherwise tested pairwise.
bool patch_fan_certified(const Soup& s, int32_t v, const int32_t* slots, int32_t n,
                         std::vector<std::array<int32_t, 2>>& wx,
                         std::vector<std::array<int32_t, 2>>& wy) {
  wx.clear();  // (x, wedge) and (y, wedge), sorted
  wy.clear();
  for (int32_t i = 0; i < n; ++i) {
    const int32_t t = slots[i] / 3, c = slots[i] % 3;
    wx.push_back({s.T[3 * t + (c + 1) % 3], i});
    wy.push_back({s.T[3 * t + (c + 2) % 3], i});
  }
  std::sort(wx.begin(), wx.end());
  std::sort(wy.begin(), wy.end());
  for (int32_t i = 1; i < n; ++i)
    if (wx[i][0] == wx[i - 1][0] || wy[i][0] == wy[i - 1][0]) return false;
  auto find = [](const std::vector<std::array<int32_t, 2>>& w, int32_t key) {
    auto it = std::lower_bound(w.begin(), w.end(), std::array<int32_t, 2>{key, INT32_MIN});
    return it != w.end() && (*it)[0] == key ? (*it)[1] : -1;
  };
  // the start: the wedge whose x is no wedge's y (none: a closed chain, start anywhere)
  int32_t start = -1, starts = 0;
  for (int32_t i = 0; i < n; ++i)
    if (find(wy, wx[i][0]) < 0) {
      start = wx[i][1];
      ++starts;
    }
  if (starts > 1) return false;
  const bool closed = starts == 0;
  if (closed) start = 0;
  auto xy = [&](int32_t i, int32_t& x, int32_t& y) {
    const int32_t t = slots[i] / 3, c = slots[i] % 3;
    x = s.T[3 * t + (c + 1) % 3];
    y = s.T[3 * t + (c + 2) % 3];
  };
  const double* pv = s.vp(v);
  int32_t x0, y0;
  xy(start, x0, y0);
  const int k = dominant_axis(pv, s.vp(x0), s.vp(y0));
  const int i2 = (k + 1) % 3, j2 = (k + 2) % 3;
  auto same2 = [&](const double* p, const double* q) { return p[i2] == q[i2] && p[j2] == q[j2]; };
  int sgn = 0, total = 0;
  int32_t w = start;
  for (int32_t step = 0; step < n; ++step) {
    int32_t x, y;
    xy(w, x, y);
    const double *px = s.vp(x), *py = s.vp(y);
    if (same2(pv, px) || same2(pv, py) || same2(px, py)) return false;
    const int o = orient2d_axis(k, pv, px, py);
    if (o == 0 || (sgn != 0 && o != sgn)) return false;
    sgn = o;
    const int qa = quadrant(k, pv, px, sgn < 0), qb = quadrant(k, pv, py, sgn < 0);
    if (qa < 0 || qb < 0) return false;
    total += (qb - qa + 4) % 4;
    const int32_t next = find(wx, y);
    if (step + 1 < n) {
      if (next < 0 || next == start) return false;
      w = next;
    } else if (closed ? next != start : next >= 0) {
      return false;
    }
  }
  return closed ? total == 4 : total <= 3;
}

// Per vertex whose umbrella is not certified (of a primitive not in skip): the flat patches
// whose triangles around it are (patch_fan_certified), as sorted keys (vertex << 32 | patch).
void certify_patch_fans(const Soup& s, const std::vector<uint8_t>& cert,
                        const std::vector<uint8_t>& skip, int threads, std::vector<uint64_t>& out) {
  const int32_t nv = s.n_verts(), nt = s.n_tris();
  std::vector<int32_t> beg(nv + 1, 0), slot(3 * static_cast<size_t>(nt));
  for (int32_t v : s.T) ++beg[v + 1];
  for (int32_t v = 0; v < nv; ++v) beg[v + 1] += beg[v];
  {
    std::vector<int32_t> fill(beg.begin(), beg.end() - 1);
    for (int32_t i = 0; i < 3 * nt; ++i) slot[fill[s.T[i]]++] = i;
  }
  const int64_t chunk = 1024, nchunks = (nv + chunk - 1) / chunk;
  std::vector<std::vector<uint64_t>> found(nchunks);
  parallel_for(nchunks, threads, [&](int64_t ci) {
    std::vector<std::pair<int32_t, int32_t>> by;  // (patch, slot)
    std::vector<int32_t> run;
    std::vector<std::array<int32_t, 2>> wx, wy;
    const int32_t e = static_cast<int32_t>(std::min<int64_t>(nv, (ci + 1) * chunk));
    for (int32_t v = static_cast<int32_t>(ci * chunk); v < e; ++v) {
      if (cert[v] || beg[v + 1] - beg[v] < 3 || skip[s.tri_prim[slot[beg[v]] / 3]]) continue;
      by.clear();
      for (int32_t i = beg[v]; i < beg[v + 1]; ++i) by.push_back({s.plane_id[slot[i] / 3], slot[i]});
      std::sort(by.begin(), by.end());
      for (size_t a = 0, b; a < by.size(); a = b) {
        for (b = a; b < by.size() && by[b].first == by[a].first; ++b) {}
        if (b - a < 3) continue;
        run.clear();
        for (size_t i = a; i < b; ++i) run.push_back(by[i].second);
        if (patch_fan_certified(s, v, run.data(), static_cast<int32_t>(run.size()), wx, wy))
          found[ci].push_back(static_cast<uint64_t>(v) << 32 | static_cast<uint32_t>(by[a].first));
      }
    }
  });
  out.clear();
  for (auto& f : found) out.insert(out.end(), f.begin(), f.end());  // (chunks in vertex order)
}

// Closed segments p1p2 and q1q2 in the projection dropping k meet; q1 == q2 (a point) is
// allowed, and both points (same_point below) are compared directly (orient2d on repeated
// points is an exact zero that costs the exact stage).
bool segs_meet_2d(int k, const double* p1, const double* p2, const double* q1, const double* q2) {
  auto within = [&](const double* p, const double* a, const double* b) {
    for (int c = 0; c < 3; ++c)
      if (c != k && !(std::min(a[c], b[c]) <= p[c] && p[c] <= std::max(a[c], b[c]))) return false;
    return true;
  };
  int d3 = orient2d_axis(k, p1, p2, q1);
  if (q1 == q2) return d3 == 0 && within(q1, p1, p2);
  int d4 = orient2d_axis(k, p1, p2, q2);
  int d1 = orient2d_axis(k, q1, q2, p1), d2 = orient2d_axis(k, q1, q2, p2);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && within(p1, q1, q2)) || (d2 == 0 && within(p2, q1, q2)) ||
         (d3 == 0 && within(q1, p1, p2)) || (d4 == 0 && within(q2, p1, p2));
}

// Triangles x and y sharing no vertex whose boxes only touch: for the coordinates k in a set
// K, hi_k of one = lo_k of the other = c_k. Their intersection then lies in the planes
// x_k = c_k, where each triangle is the hull of its vertices on all of them (within its box a
// convex combination reaches x_k = c_k only on such vertices): a vertex, an edge or all of
// it, decided on those (comparisons; orient2d on input points when K is one coordinate).
// Returns -1 when the boxes overlap with positive extent in every coordinate.
int touching_boxes_meet(const Soup& s, int32_t x, int32_t y) {
  const Box &bx = s.tri_box[x], &by = s.tri_box[y];
  double c[3] = {0, 0, 0};
  bool on[3];
  int nk = 0, k1 = -1;
  for (int k = 0; k < 3; ++k) {
    on[k] = true;
    if (bx.hi[k] == by.lo[k]) c[k] = bx.hi[k];
    else if (by.hi[k] == bx.lo[k]) c[k] = by.hi[k];
    else on[k] = false;
    if (on[k]) {
      ++nk;
      k1 = k;
    }
  }
  if (nk == 0) return -1;
  const double* A[3];
  const double* B[3];
  int na = 0, nb = 0;
  auto in_planes = [&](const double* p) {
    for (int k = 0; k < 3; ++k)
      if (on[k] && p[k] != c[k]) return false;
    return true;
  };
  for (int i = 0; i < 3; ++i) {
    const double* p = s.vp(s.tv(x)[i]);
    const double* q = s.vp(s.tv(y)[i]);
    if (in_planes(p)) A[na++] = p;
    if (in_planes(q)) B[nb++] = q;
  }
  if (na == 0 || nb == 0) return 0;
  if (nk == 3) return 1;  // both reach the one common corner of the boxes
  if (nk == 2) {
    // on one axis-parallel line: overlap of the coordinate intervals along it
    int m = !on[0] ? 0 : !on[1] ? 1 : 2;
    double alo = A[0][m], ahi = A[0][m], blo = B[0][m], bhi = B[0][m];
    for (int i = 1; i < na; ++i) alo = std::min(alo, A[i][m]), ahi = std::max(ahi, A[i][m]);
    for (int i = 1; i < nb; ++i) blo = std::min(blo, B[i][m]), bhi = std::max(bhi, B[i][m]);
    return std::max(alo, blo) <= std::min(ahi, bhi);
  }
  const int k = k1;
  if (na < nb) {
    std::swap(A, B);
    std::swap(na, nb);
  }
  if (na == 3 && nb == 1) {  // a point in a triangle lying in the plane
    int o = orient2d_axis(k, A[0], A[1], A[2]);
    for (int i = 0; i < 3; ++i)
      if (orient2d_axis(k, A[i], A[(i + 1) % 3], B[0]) * o < 0) return 0;
    return 1;
  }
  if (na == 3)
    return nb == 3 ? tri_tri_intersect_coplanar(k, A[0], A[1], A[2], B[0], B[1], B[2])
                   : seg_tri_intersect_coplanar(k, B[0], B[nb - 1], A[0], A[1], A[2]);
  if (na == 1)  // two points
    return A[0][0] == B[0][0] && A[0][1] == B[0][1] && A[0][2] == B[0][2];
  return segs_meet_2d(k, A[0], A[na - 1], B[0], B[nb - 1]);
}

// Do triangles x and y of the same primitive intersect improperly? cert: certify_umbrellas.
bool bad_pair(const Soup& s, int32_t x, int32_t y, const std::vector<uint8_t>& cert,
              const std::vector<uint64_t>& fans) {
  const int32_t* a = s.tv(x);
  const int32_t* b = s.tv(y);
  int shared = 0, ia = -1, ib = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        ++shared;
        ia = i;
        ib = j;
      }
  // exactly coplanar (certified by the plane classes): straight to the 2D tests
  bool coplanar = s.plane_id[x] == s.plane_id[y];
  if (shared == 1) {  // meet only at the shared vertex?
    if (cert[a[ia]]) return false;
    const uint64_t key = static_cast<uint64_t>(a[ia]) << 32 | static_cast<uint32_t>(s.plane_id[x]);
    if (coplanar && std::binary_search(fans.begin(), fans.end(), key)) return false;
  }
  if (shared == 2 && !coplanar) {
    // partners across their shared edge were compared by the plane classes' exact orient3d
    // (mesh.cpp): different classes, not coplanar, so no fold
    for (int e = 0; e < 3; ++e) {
      int32_t u = a[e], w = a[(e + 1) % 3];
      if ((u == b[0] || u == b[1] || u == b[2]) && (w == b[0] || w == b[1] || w == b[2])) {
        int32_t n = s.adj[3 * x + e];
        if (n >= 0 && n / 3 == y) return false;
      }
    }
  }
  int k = coplanar ? dominant_axis(s.vp(a[0]), s.vp(a[1]), s.vp(a[2])) : 0;
  if (shared == 0) {
    int touch = touching_boxes_meet(s, x, y);
    if (touch >= 0) return touch != 0;
    if (coplanar)
      return tri_tri_intersect_coplanar(k, s.vp(a[0]), s.vp(a[1]), s.vp(a[2]), s.vp(b[0]),
                                        s.vp(b[1]), s.vp(b[2]));
    return tri_tri_intersect_closed(s.vp(a[0]), s.vp(a[1]), s.vp(a[2]), s.vp(b[0]), s.vp(b[1]),
                                    s.vp(b[2]));
  }
  if (shared == 1) {
    // a = (v, a1, a2), b = (v, b1, b2): improper iff edge a1a2 meets b or edge b1b2 meets a
    const double* v = s.vp(a[ia]);
    const double *a1 = s.vp(a[(ia + 1) % 3]), *a2 = s.vp(a[(ia + 2) % 3]);
    const double *b1 = s.vp(b[(ib + 1) % 3]), *b2 = s.vp(b[(ib + 2) % 3]);
    if (coplanar)
      return seg_tri_intersect_coplanar(k, a1, a2, v, b1, b2) ||
             seg_tri_intersect_coplanar(k, b1, b2, v, a1, a2);
    return seg_tri_intersect_closed(a1, a2, v, b1, b2) || seg_tri_intersect_closed(b1, b2, v, a1, a2);
  }
  if (shared == 2) {
    int wa = -1, wb = -1;
    for (int i = 0; i < 3; ++i) {
      if (a[i] != b[0] && a[i] != b[1] && a[i] != b[2]) wa = a[i];
      if (b[i] != a[0] && b[i] != a[1] && b[i] != a[2]) wb = b[i];
    }
    int u = -1, v = -1;
    for (int i = 0; i < 3; ++i)
      if (a[i] != wa) (u < 0 ? u : v) = a[i];
    if (coplanar) return shared_edge_fold_coplanar(k, s.vp(u), s.vp(v), s.vp(wa), s.vp(wb));
    return shared_edge_fold(s.vp(u), s.vp(v), s.vp(wa), s.vp(wb));
  }
  return true;  // the same triangle twice
}

}  // namespace

void find_self_intersections(const Soup& soup, const std::vector<Bvh>& bvhs, int threads,
                             bool strict, SelfIntersections& out) {
  out.prim.assign(soup.n_prims, 0);
  out.pairs.clear();
  // (whole primitives first: a certified one has no pair to test)
  std::vector<uint8_t> star(soup.n_prims, 0);
  parallel_for(soup.n_prims, threads, [&](int64_t p) { star[p] = star_certified(soup, static_cast<int32_t>(p)); });
  out.star_certified = std::count(star.begin(), star.end(), 1);
  std::vector<uint8_t> cert;
  certify_umbrellas(soup, star, threads, cert);
  std::vector<uint64_t> fans;
  certify_patch_fans(soup, cert, star, threads, fans);
  // independent parts of every primitive's self traversal (a large primitive in many), all
  // run by one parallel loop; each part keeps its own pairs. (A clean primitive costs the
  // same with strict or not: every pair is tested once. With strict, all pairs are found
  // too, so that the one reported, the smallest, does not depend on the schedule.)
  struct Task {
    int32_t prim;
    Bvh::NodePair start;
  };
  std::vector<Task> tasks;
  std::vector<Bvh::NodePair> parts;
  const size_t want = threads > 1 ? 32 * static_cast<size_t>(threads) : 1;
  for (int32_t p = 0; p < soup.n_prims; ++p) {
    if (star[p]) continue;
    bvhs[p].self_pair_tasks(soup.prim_tbegin[p + 1] - soup.prim_tbegin[p] > 2048 ? want : 1, parts);
    for (auto& np : parts) tasks.push_back({p, np});
  }
  std::vector<std::vector<std::pair<int32_t, int32_t>>> found(tasks.size());
  parallel_for(static_cast<int64_t>(tasks.size()), threads, [&](int64_t i) {
    auto& mine = found[i];
    bvhs[tasks[i].prim].self_pairs_from(tasks[i].start, soup.tri_box, [&](int32_t x, int32_t y) {
      if (bad_pair(soup, x, y, cert, fans)) mine.push_back({std::min(x, y), std::max(x, y)});
    });
  });
  std::vector<std::vector<std::pair<int32_t, int32_t>>> per(soup.n_prims);
  for (size_t i = 0; i < tasks.size(); ++i)
    per[tasks[i].prim].insert(per[tasks[i].prim].end(), found[i].begin(), found[i].end());
  for (int p = 0; p < soup.n_prims; ++p) {
    if (per[p].empty()) continue;
    std::sort(per[p].begin(), per[p].end());
    if (strict) {
      int32_t ox = soup.tri_orig[per[p][0].first], oy = soup.tri_orig[per[p][0].second];
      std::ostringstream s;
      s << soup.who(p) << ": self-intersecting (faces " << std::min(ox, oy) << " and "
        << std::max(ox, oy) << " intersect)";
      throw InputError(s.str());
    }
    out.prim[p] = 1;
    out.pairs.insert(out.pairs.end(), per[p].begin(), per[p].end());
  }
}

void check_self_intersections(const Soup& soup, const std::vector<Bvh>& bvhs, int threads) {
  SelfIntersections unused;
  find_self_intersections(soup, bvhs, threads, true, unused);
}

}  // namespace ncsg
