#include "mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "parallel.hpp"
#include "predicates.hpp"

namespace ncsg {

std::string Soup::who(int prim) const {
  std::ostringstream s;
  s << "primitive " << prim << " '" << names[prim] << "'";
  return s.str();
}

namespace {

struct LFace {
  int32_t v[3];  // local vertex indices
  int32_t orig;  // index of the input face it comes from
};

struct LocalPrim {
  std::vector<LFace> tris;     // kept (and repaired) faces
  std::vector<int32_t> adj;    // 3 per kept triangle: local neighbour*3+edge or -1
  std::vector<int32_t> ring;   // 3 per kept triangle: next face edge around the fan, or -1
  int64_t nonmanifold = 0;
  bool inside_out = false;
  bool repaired = false;
  int64_t dropped = 0;
  double abs_min = std::numeric_limits<double>::infinity(), abs_max = 0;
};

std::string who_of(int i, const std::string& name) {
  std::ostringstream s;
  s << "primitive " << i << " '" << name << "'";
  return s.str();
}

// Sign of the signed volume of the kept triangles, exactly.
int volume_sign(const PrimInput& p, const std::vector<LFace>& tris) {
  const double* o = p.V + 3 * static_cast<int64_t>(tris[0].v[0]);
  double sum = 0, perm = 0;
  for (const LFace& f : tris) {
    const int32_t* t = f.v;
    const double *a = p.V + 3 * static_cast<int64_t>(t[0]), *b = p.V + 3 * static_cast<int64_t>(t[1]),
                 *c = p.V + 3 * static_cast<int64_t>(t[2]);
    double ax = a[0] - o[0], ay = a[1] - o[1], az = a[2] - o[2];
    double bx = b[0] - o[0], by = b[1] - o[1], bz = b[2] - o[2];
    double cx = c[0] - o[0], cy = c[1] - o[1], cz = c[2] - o[2];
    double m1 = by * cz, m2 = bz * cy, m3 = bx * cz, m4 = bz * cx, m5 = bx * cy, m6 = by * cx;
    sum += ax * (m1 - m2) - ay * (m3 - m4) + az * (m5 - m6);
    perm += std::fabs(ax) * (std::fabs(m1) + std::fabs(m2)) +
            std::fabs(ay) * (std::fabs(m3) + std::fabs(m4)) +
            std::fabs(az) * (std::fabs(m5) + std::fabs(m6));
  }
  double n = static_cast<double>(tris.size());
  double bound = (16.0 + 4.0 * n) * 1.1102230246251565e-16 * perm;
  if (std::isfinite(perm) && perm > 1e-250 && input_filters_enabled()) {
    if (sum > bound) return 1;
    if (-sum > bound) return -1;
  }
  Exact total;
  Exact ox(o[0]), oy(o[1]), oz(o[2]);
  for (const LFace& f : tris) {
    const int32_t* t = f.v;
    const double *a = p.V + 3 * static_cast<int64_t>(t[0]), *b = p.V + 3 * static_cast<int64_t>(t[1]),
                 *c = p.V + 3 * static_cast<int64_t>(t[2]);
    total += det3(Exact(a[0]) - ox, Exact(a[1]) - oy, Exact(a[2]) - oz, Exact(b[0]) - ox,
                  Exact(b[1]) - oy, Exact(b[2]) - oz, Exact(c[0]) - ox, Exact(c[1]) - oy,
                  Exact(c[2]) - oz);
  }
  return sign_of(total);
}

void check_coords(int index, const PrimInput& p, LocalPrim& out) {
  const std::string who = who_of(index, p.name);
  // non-finite coordinates
  int64_t bad = 0, first_bad = -1;
  for (int64_t v = 0; v < p.nv; ++v) {
    const double* x = p.V + 3 * v;
    bool ok = std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
    if (!ok) {
      if (first_bad < 0) first_bad = v;
      ++bad;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      double a = std::fabs(x[k]);
      if (a > out.abs_max) out.abs_max = a;
      if (a > 0 && a < out.abs_min) out.abs_min = a;
    }
  }
  if (bad) {
    std::ostringstream s;
    s << who << ": " << bad << " vertices with non-finite coordinates (first: vertex " << first_bad
      << ")";
    throw InputError(s.str());
  }
}

struct Topo {
  int64_t boundary = 0, unpaired = 0, nonmanifold = 0;
  int64_t bad_fans = 0;  // non-manifold edges whose fan does not alternate in orientation
  std::vector<int32_t> adj;   // 3 per face: 3 * neighbour + edge, or -1
  std::vector<int32_t> ring;  // 3 per face: next face edge around the edge's fan, or -1
};

// Radially sort the faces around the edge (u, v) (u < v, local ids) and pair them (Barki
// §7.1-7.2). slots: 3 * face + edge; fwd: the face uses the edge as u -> v. Exact: the
// angle of face (.., w) around the axis v - u is compared by half-turn (orient3d against a
// reference face, orient2d in the reference plane for the exactly coplanar cases) and then
// by orient3d(u, v, w1, w2) (= n1 . (w2 - u), n1 = (v - u) x (w1 - u): positive when w2 is
// less than a half-turn ahead of w1 in the positive sense about v - u).
// Positive rotation from w moves towards the normal of a face using u -> v, so the wedge
// behind such a face precedes it in the sorted order; it is paired with its predecessor,
// which must use v -> u (its back faces the same wedge). Returns false if the fan does not
// alternate (a fold or an inconsistently oriented fan).
bool pair_fan(const double* V, const std::vector<LFace>& faces, int32_t u, int32_t v,
              const std::vector<std::pair<int32_t, bool>>& slots, Topo& t) {
  auto P = [&](int32_t i) { return V + 3 * static_cast<int64_t>(i); };
  auto third = [&](int32_t slot) {
    const LFace& f = faces[slot / 3];
    return f.v[(slot % 3 + 2) % 3];
  };
  const double *pu = P(u), *pv = P(v);
  int ref = -1;
  for (size_t i = 0; i < slots.size() && ref < 0; ++i)
    if (!collinear3d(pu, pv, P(third(slots[i].first)))) ref = static_cast<int>(i);
  if (ref < 0) return false;
  const double* w0 = P(third(slots[ref].first));
  int k0 = dominant_axis(pu, pv, w0);
  int s0 = orient2d_axis(k0, pu, pv, w0);
  struct Item {
    int32_t slot;
    bool fwd;
    int half;
    const double* w;
  };
  std::vector<Item> it;
  for (auto& [slot, fwd] : slots) {
    const double* w = P(third(slot));
    int o = orient3d(pu, pv, w0, w);
    int h;
    if (o > 0) h = 0;
    else if (o < 0) h = 1;
    else {
      int s = orient2d_axis(k0, pu, pv, w) * s0;
      if (s == 0) return false;  // a zero-area face (not expected here)
      h = s > 0 ? 0 : 1;
    }
    it.push_back({slot, fwd, h, w});
  }
  std::sort(it.begin(), it.end(), [&](const Item& a, const Item& b) {
    if (a.half != b.half) return a.half < b.half;
    if (a.w == b.w) return a.slot < b.slot;
    int o = orient3d(pu, pv, a.w, b.w);
    if (o != 0) return o > 0;
    return a.slot < b.slot;  // the same direction: a fold (reported by validation)
  });
  size_t m = it.size();
  for (size_t i = 0; i < m; ++i) {
    const Item& a = it[i];
    const Item& n = it[(i + 1) % m];
    t.ring[a.slot] = n.slot;
    if (a.half == n.half && m > 1 && a.w != n.w && orient3d(pu, pv, a.w, n.w) == 0) return false;
  }
  for (size_t i = 0; i < m; ++i) {
    if (!it[i].fwd) continue;
    const Item& prev = it[(i + m - 1) % m];
    if (prev.fwd) return false;
    t.adj[it[i].slot] = prev.slot;
    t.adj[prev.slot] = it[i].slot;
  }
  return true;
}

// Topology on indices: every undirected edge used once in each direction.
Topo topology(const std::vector<LFace>& faces, const double* V, int threads) {
  struct E {
    uint64_t key;  // (lo << 32) | hi
    int32_t slot;  // 3 * face + edge
    bool fwd;      // used as lo -> hi
    bool operator<(const E& o) const { return key != o.key ? key < o.key : slot < o.slot; }
  };
  // The edges ordered by (key, slot): bucketed by their lower vertex in slot order (a
  // counting sort, linear), then each bucket -- the few edges at one vertex -- by higher
  // vertex. The same order as one sort of all (key, slot), without its n log n.
  int32_t nv = 0;
  for (const LFace& f : faces) nv = std::max({nv, f.v[0] + 1, f.v[1] + 1, f.v[2] + 1});
  std::vector<int32_t> start(static_cast<size_t>(nv) + 1, 0);
  for (const LFace& f : faces)
    for (int k = 0; k < 3; ++k) ++start[std::min(f.v[k], f.v[(k + 1) % 3]) + 1];
  for (int32_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<E> edges(3 * faces.size());
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < faces.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        uint64_t u = static_cast<uint32_t>(faces[i].v[k]), v = static_cast<uint32_t>(faces[i].v[(k + 1) % 3]);
        bool fwd = u < v;
        uint64_t lo = fwd ? u : v, hi = fwd ? v : u;
        edges[fill[lo]++] = {(lo << 32) | hi, static_cast<int32_t>(3 * i + k), fwd};
      }
  }
  parallel_for(nv, threads, [&](int64_t v) {
    auto b = edges.begin() + start[v], e = edges.begin() + start[v + 1];
    if (e - b > 1) std::sort(b, e);
  }, 4096);
  Topo t;
  t.adj.assign(3 * faces.size(), -1);
  t.ring.assign(3 * faces.size(), -1);
  std::vector<std::pair<int32_t, bool>> fan;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int nf = 0;
    while (j < edges.size() && edges[j].key == edges[i].key) {
      nf += edges[j].fwd;
      ++j;
    }
    int total = static_cast<int>(j - i);
    if (total == 1) ++t.boundary;
    if (nf != total - nf) ++t.unpaired;
    if (total > 2) ++t.nonmanifold;
    if (total == 2 && nf == 1) {
      t.adj[edges[i].slot] = edges[i + 1].slot;
      t.adj[edges[i + 1].slot] = edges[i].slot;
      t.ring[edges[i].slot] = edges[i + 1].slot;
      t.ring[edges[i + 1].slot] = edges[i].slot;
    } else if (total > 2 && nf == total - nf && V) {
      fan.clear();
      for (size_t x = i; x < j; ++x) fan.push_back({edges[x].slot, edges[x].fwd});
      uint64_t key = edges[i].key;
      if (!pair_fan(V, faces, static_cast<int32_t>(key >> 32), static_cast<int32_t>(key & 0xffffffffu), fan, t))
        ++t.bad_fans;
    }
    i = j;
  }
  return t;
}

// Is m strictly inside the segment u-v (exactly)?
bool strictly_between(const double* u, const double* m, const double* v) {
  bool same_u = u[0] == m[0] && u[1] == m[1] && u[2] == m[2];
  bool same_v = v[0] == m[0] && v[1] == m[1] && v[2] == m[2];
  if (same_u || same_v) return false;
  for (int k = 0; k < 3; ++k)
    if (!(std::min(u[k], v[k]) <= m[k] && m[k] <= std::max(u[k], v[k]))) return false;
  return collinear3d(u, m, v);
}

inline uint64_t dkey(int32_t u, int32_t v) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(u)) << 32) | static_cast<uint32_t>(v);
}

// Close T-junctions: an unpaired edge u -> v whose reverse side runs v -> m -> ... -> u through
// vertices lying exactly on the segment is split at those vertices. Exact; the geometry is
// unchanged (a face is cut into two coplanar ones).
void close_t_junctions(const PrimInput& p, std::vector<LFace>& faces) {
  std::unordered_map<uint64_t, int32_t> edge_face;
  edge_face.reserve(3 * faces.size());
  for (size_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k) edge_face[dkey(faces[i].v[k], faces[i].v[(k + 1) % 3])] = static_cast<int32_t>(i);
  std::unordered_map<int32_t, std::vector<int32_t>> out_unpaired;  // start -> ends
  std::vector<std::pair<int32_t, int32_t>> work;
  for (auto& [k, f] : edge_face) {
    int32_t u = static_cast<int32_t>(k >> 32), v = static_cast<int32_t>(k & 0xffffffffu);
    if (edge_face.count(dkey(v, u))) continue;
    out_unpaired[u].push_back(v);
    work.push_back({u, v});
  }
  std::sort(work.begin(), work.end());  // deterministic
  for (auto& [u, l] : out_unpaired) std::sort(l.begin(), l.end());
  auto unpaired = [&](int32_t a, int32_t b) {
    auto it = out_unpaired.find(a);
    return it != out_unpaired.end() && std::find(it->second.begin(), it->second.end(), b) != it->second.end();
  };
  auto drop = [&](int32_t a, int32_t b) {
    auto& l = out_unpaired[a];
    l.erase(std::remove(l.begin(), l.end(), b), l.end());
  };
  const double* V = p.V;
  size_t guard = 0;
  while (!work.empty()) {
    if (++guard > 4 * faces.size() + 1000) break;
    auto [u, v] = work.back();
    work.pop_back();
    if (!unpaired(u, v)) continue;
    auto it = out_unpaired.find(v);
    if (it == out_unpaired.end()) continue;
    int32_t m = -1;
    for (int32_t c : it->second)
      if (c != u && strictly_between(V + 3 * static_cast<int64_t>(u), V + 3 * static_cast<int64_t>(c),
                                     V + 3 * static_cast<int64_t>(v))) {
        m = c;
        break;
      }
    if (m < 0) continue;
    auto fi = edge_face.find(dkey(u, v));
    if (fi == edge_face.end()) continue;
    int32_t f = fi->second;
    LFace F = faces[f];
    int k = 0;
    while (!(F.v[k] == u && F.v[(k + 1) % 3] == v)) ++k;
    int32_t x = F.v[(k + 2) % 3];
    // (u, v, x) -> (u, m, x) and (m, v, x)
    LFace F1{{u, m, x}, F.orig}, F2{{m, v, x}, F.orig};
    int32_t g = static_cast<int32_t>(faces.size());
    faces[f] = F1;
    faces.push_back(F2);
    edge_face.erase(dkey(u, v));
    edge_face[dkey(u, m)] = f;
    edge_face[dkey(m, x)] = f;
    edge_face[dkey(x, u)] = f;
    edge_face[dkey(m, v)] = g;
    edge_face[dkey(v, x)] = g;
    edge_face[dkey(x, m)] = g;
    drop(u, v);
    drop(v, m);  // now paired by m -> v
    if (unpaired(m, u)) {
      drop(m, u);
    } else {
      out_unpaired[u].push_back(m);
      work.push_back({u, m});
    }
  }
}

// Merge vertices with bit-identical coordinates (to the smallest index).
void merge_coincident(const PrimInput& p, std::vector<LFace>& faces) {
  std::vector<int32_t> order(static_cast<size_t>(p.nv));
  std::iota(order.begin(), order.end(), 0);
  auto lt = [&](int32_t a, int32_t b) {
    const double *x = p.V + 3 * static_cast<int64_t>(a), *y = p.V + 3 * static_cast<int64_t>(b);
    for (int k = 0; k < 3; ++k)
      if (x[k] != y[k]) return x[k] < y[k];
    return a < b;
  };
  std::sort(order.begin(), order.end(), lt);
  std::vector<int32_t> rep(static_cast<size_t>(p.nv));
  for (size_t i = 0; i < order.size(); ++i) {
    const double* x = p.V + 3 * static_cast<int64_t>(order[i]);
    if (i > 0) {
      const double* y = p.V + 3 * static_cast<int64_t>(order[i - 1]);
      if (x[0] == y[0] && x[1] == y[1] && x[2] == y[2]) {
        rep[order[i]] = rep[order[i - 1]];
        continue;
      }
    }
    rep[order[i]] = order[i];
  }
  std::vector<LFace> out;
  out.reserve(faces.size());
  for (LFace f : faces) {
    for (auto& v : f.v) v = rep[v];
    if (f.v[0] == f.v[1] || f.v[1] == f.v[2] || f.v[2] == f.v[0]) continue;
    out.push_back(f);
  }
  faces.swap(out);
}

void check_prim(int index, const PrimInput& p, LocalPrim& out, int threads) {
  const std::string who = who_of(index, p.name);
  if (p.nf == 0) throw InputError(who + ": no faces");
  int64_t oob = 0;
  for (int64_t i = 0; i < 3 * p.nf; ++i)
    if (p.F[i] < 0 || p.F[i] >= p.nv) ++oob;
  if (oob) {
    std::ostringstream s;
    s << who << ": " << oob << " face indices out of range 0.." << (p.nv - 1);
    throw InputError(s.str());
  }
  if (p.nv > std::numeric_limits<int32_t>::max() / 2 ||
      p.nf > std::numeric_limits<int32_t>::max() / 4)
    throw InputError(who + ": too large");

  // Faces with a repeated index bound nothing and their edges cancel: drop them first.
  std::vector<LFace> faces;
  faces.reserve(static_cast<size_t>(p.nf));
  for (int64_t f = 0; f < p.nf; ++f) {
    const int64_t* t = p.F + 3 * f;
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      ++out.dropped;
      continue;
    }
    faces.push_back({{static_cast<int32_t>(t[0]), static_cast<int32_t>(t[1]), static_cast<int32_t>(t[2])},
                     static_cast<int32_t>(f)});
  }
  if (faces.empty()) throw InputError(who + ": no faces (all degenerate)");
  Topo t0 = topology(faces, p.V, threads);
  if (!t0.boundary && t0.unpaired) {
    std::ostringstream s;
    s << who << ": inconsistently oriented, " << t0.unpaired
      << " edges used more often in one direction than the other";
    throw InputError(s.str());
  }
  // Exactly collinear triangles (zero area) bound no volume: drop them. If that, or the input,
  // leaves the surface combinatorially open although it is geometrically closed (T-junctions,
  // split vertices), repair it exactly.
  size_t before = faces.size();
  std::vector<uint8_t> flat(faces.size());
  parallel_for(static_cast<int64_t>(faces.size()), threads, [&](int64_t i) {
    const LFace& f = faces[i];
    flat[i] = collinear3d(p.V + 3 * static_cast<int64_t>(f.v[0]), p.V + 3 * static_cast<int64_t>(f.v[1]),
                          p.V + 3 * static_cast<int64_t>(f.v[2]));
  }, 1024);
  {
    size_t w = 0;
    for (size_t i = 0; i < faces.size(); ++i)
      if (!flat[i]) faces[w++] = faces[i];
    faces.resize(w);
  }
  out.dropped += static_cast<int64_t>(before - faces.size());
  if (faces.empty()) throw InputError(who + ": no faces (all degenerate)");
  Topo t = t0;
  if (t0.boundary || faces.size() != before) {
    if (t0.boundary) merge_coincident(p, faces);
    close_t_junctions(p, faces);
    t = topology(faces, p.V, threads);
    out.repaired = true;
  }
  if (t.boundary) {
    std::ostringstream s;
    s << who << ": not closed, " << (t0.boundary ? t0.boundary : t.boundary) << " boundary edges";
    throw InputError(s.str());
  }
  if (t.unpaired) {
    std::ostringstream s;
    s << who << ": inconsistently oriented, " << t.unpaired
      << " edges used more often in one direction than the other";
    throw InputError(s.str());
  }
  if (t.bad_fans) {
    std::ostringstream s;
    s << who << ": self-intersecting, " << t.bad_fans
      << " non-manifold edges whose faces fold onto each other or do not alternate in orientation";
    throw InputError(s.str());
  }
  out.tris = std::move(faces);
  out.adj = std::move(t.adj);
  out.ring = std::move(t.ring);
  out.nonmanifold = t.nonmanifold;
  int vs = volume_sign(p, out.tris);
  if (vs == 0) throw InputError(who + ": zero volume");
  out.inside_out = vs < 0;
}

}  // namespace

// Four points certainly coplanar by comparisons alone: for some coordinate k their
// projections dropping k take at most two distinct positions (they then lie in a plane
// parallel to axis k, e.g. a vertical rectangle, or all share x_k: a flat cap). Saves the
// exact stage of orient3d, which an exact zero always reaches.
static bool axis_coplanar(const double* a, const double* b, const double* c, const double* d) {
  const double* P[4] = {a, b, c, d};
  for (int k = 0; k < 3; ++k) {
    int i = (k + 1) % 3, j = (k + 2) % 3;
    const double* q = nullptr;  // a second distinct projection
    bool ok = true;
    for (int n = 1; n < 4 && ok; ++n) {
      if (P[n][i] == a[i] && P[n][j] == a[j]) continue;
      if (!q) q = P[n];
      else ok = P[n][i] == q[i] && P[n][j] == q[j];
    }
    if (ok) return true;
  }
  return false;
}

void build_soup(const std::vector<PrimInput>& prims, Soup& soup, int threads) {
  int n = static_cast<int>(prims.size());
  std::vector<LocalPrim> local(n);
  parallel_for(n, threads, [&](int64_t i) { check_coords(static_cast<int>(i), prims[i], local[i]); });
  double amin = std::numeric_limits<double>::infinity(), amax = 0;
  for (auto& l : local) {
    amin = std::min(amin, l.abs_min);
    amax = std::max(amax, l.abs_max);
  }
  if (amax > 0) note_input_range(amin, amax);
  parallel_for(n, threads, [&](int64_t i) { check_prim(static_cast<int>(i), prims[i], local[i], threads); });

  soup = Soup();
  soup.n_prims = n;
  soup.prim_vbegin.assign(n + 1, 0);
  soup.prim_tbegin.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) {
    soup.prim_vbegin[i + 1] = soup.prim_vbegin[i] + static_cast<int32_t>(prims[i].nv);
    soup.prim_tbegin[i + 1] = soup.prim_tbegin[i] + static_cast<int32_t>(local[i].tris.size());
    soup.names.push_back(prims[i].name);
    soup.inside_out.push_back(local[i].inside_out);
    soup.dropped_degenerate += local[i].dropped;
    soup.nonmanifold_edges += local[i].nonmanifold;
  }
  size_t nv = soup.prim_vbegin[n], nt = soup.prim_tbegin[n];
  soup.V.resize(3 * nv);
  soup.T.resize(3 * nt);
  soup.tri_prim.resize(nt);
  soup.tri_orig.resize(nt);
  soup.adj.resize(3 * nt);
  soup.fan_next.resize(3 * nt);
  soup.tri_box.resize(nt);
  soup.plane_id.resize(nt);
  soup.prim_box.resize(n);
  parallel_for(n, threads, [&](int64_t i) {
    const PrimInput& p = prims[i];
    const LocalPrim& l = local[i];
    int32_t vb = soup.prim_vbegin[i], tb = soup.prim_tbegin[i];
    std::copy(p.V, p.V + 3 * p.nv, soup.V.begin() + 3 * static_cast<size_t>(vb));
    Box pb = Box::empty();
    for (size_t k = 0; k < l.tris.size(); ++k) {
      int32_t t = tb + static_cast<int32_t>(k);
      const int32_t* f = l.tris[k].v;
      Box b = Box::empty();
      for (int j = 0; j < 3; ++j) {
        soup.T[3 * t + j] = vb + f[j];
        b.add(p.V + 3 * static_cast<int64_t>(f[j]));
        int32_t a = l.adj[3 * k + j];
        soup.adj[3 * t + j] = a < 0 ? -1 : 3 * tb + a;
        int32_t r = l.ring[3 * k + j];
        soup.fan_next[3 * t + j] = r < 0 ? -1 : 3 * tb + r;
      }
      soup.tri_prim[t] = static_cast<int32_t>(i);
      soup.plane_id[t] = t;
      soup.tri_orig[t] = l.tris[k].orig;
      soup.tri_box[t] = b;
      pb.add(b);
    }
    soup.prim_box[i] = pb;
  });
  // coplanar neighbour classes: the exact tests per edge in parallel, then union-find within
  // each primitive
  const int32_t ntris = soup.n_tris();
  std::vector<uint8_t> coplanar_edge(3 * static_cast<size_t>(ntris), 0);
  parallel_for(ntris, threads, [&](int64_t t) {
    for (int k = 0; k < 3; ++k) {
      int32_t a = soup.adj[3 * t + k];
      if (a < 0 || a / 3 < t) continue;
      int32_t u = a / 3;
      const int32_t* v = soup.tv(static_cast<int32_t>(t));
      int32_t w2 = soup.T[3 * u + (a % 3 + 2) % 3];
      coplanar_edge[3 * t + k] =
          axis_coplanar(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]), soup.vp(w2)) ||
          orient3d(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]), soup.vp(w2)) == 0;
    }
  }, 1024);
  parallel_for(n, threads, [&](int64_t i) {
    int32_t tb = soup.prim_tbegin[i], te = soup.prim_tbegin[i + 1];
    auto find = [&](int32_t x) {
      while (soup.plane_id[x] != x) {
        soup.plane_id[x] = soup.plane_id[soup.plane_id[x]];
        x = soup.plane_id[x];
      }
      return x;
    };
    for (int32_t t = tb; t < te; ++t)
      for (int k = 0; k < 3; ++k) {
        if (!coplanar_edge[3 * t + k]) continue;
        int32_t u = soup.adj[3 * t + k] / 3;
        int32_t ra = find(t), rb = find(u);
        if (ra != rb) soup.plane_id[std::max(ra, rb)] = std::min(ra, rb);
      }
    for (int32_t t = tb; t < te; ++t) soup.plane_id[t] = find(t);
  });
}

}  // namespace ncsg
