#include "output.hpp"

#include <algorithm>
#include <array>

#include "parallel.hpp"

namespace ncsg {

namespace {

struct Ess {
  int32_t p, q;       // directed as the edge of the sub-triangle on its left
  int8_t left, right;  // decisions on either side
};

struct FaceOut {
  std::vector<Ess> ess;
  int64_t pseudo = 0;
  bool any_kept = false;
  std::array<std::vector<int32_t>, 3> need;  // points needed on each face edge (not corners)
  std::vector<std::array<int32_t, 3>> tris;  // output triangles (oriented)
  bool retess = false;
};

// The face edge (0..2) a point lies on, or -1 (corners and interior points).
int edge_of_point(const Soup& soup, const PointTable& pts, int32_t face, int32_t pid) {
  if (pts.is_input(pid)) return -1;
  const PointKey& k = pts.key(pid);
  if (k.kind != static_cast<uint8_t>(PKind::LPI)) return -1;
  const int32_t* v = soup.tv(face);
  for (int e = 0; e < 3; ++e) {
    int32_t a = std::min(v[e], v[(e + 1) % 3]), b = std::max(v[e], v[(e + 1) % 3]);
    if (k.a == a && k.b == b) return e;
  }
  return -1;
}

void emit(std::vector<std::array<int32_t, 3>>& out, const int32_t v[3], int8_t d) {
  if (d == kKeep) out.push_back({v[0], v[1], v[2]});
  else if (d == kFlip) out.push_back({v[0], v[2], v[1]});
}

void sort_unique(std::vector<int32_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

void prune_faces(const Soup& soup, const PointTable& pts, const std::vector<int32_t>& tess_of,
                 const std::vector<FaceTess>& tess, const ClassifyOutput& cls,
                 std::vector<std::vector<std::array<int32_t, 3>>>& tris, OutputStats& stats,
                 int threads, const CollinearTest* collinear) {
  const int64_t nfaces = static_cast<int64_t>(tess.size());
  std::vector<FaceOut> fo(nfaces);
  // 1. essential pieces and the points each face needs on its edges
  parallel_for(nfaces, threads, [&](int64_t fi) {
    const FaceTess& ft = tess[fi];
    const auto& dec = cls.sub_decision[fi];
    FaceOut& o = fo[fi];
    for (size_t j = 0; j < ft.tris.size(); ++j) {
      if (dec[j] != kDiscard) o.any_kept = true;
      const SubTri& s = ft.tris[j];
      for (int e = 0; e < 3; ++e) {
        if (s.tag[e] < 0 || s.nb[e] < static_cast<int32_t>(j)) continue;
        int8_t other = dec[s.nb[e]];
        if (other == dec[j]) {
          ++o.pseudo;
          continue;
        }
        o.ess.push_back({s.v[e], s.v[(e + 1) % 3], dec[j], other});
      }
    }
    for (const Ess& e : o.ess)
      for (int32_t p : {e.p, e.q}) {
        int k = edge_of_point(soup, pts, ft.face, p);
        if (k >= 0) o.need[k].push_back(p);
      }
    for (auto& n : o.need) sort_unique(n);
  }, 16);

  // 2./3. union with the neighbours' needs, then the output triangles of each face
  parallel_for(nfaces, threads, [&](int64_t fi) {
    const FaceTess& ft = tess[fi];
    const auto& dec = cls.sub_decision[fi];
    FaceOut& o = fo[fi];
    if (!o.any_kept) return;
    int32_t t = ft.face;
    std::array<std::vector<int32_t>, 3> need = o.need;
    for (int k = 0; k < 3; ++k) {
      // every other face around the edge (one on a manifold edge, the whole radial fan on a
      // non-manifold one), so that all of them keep the same points on it
      const int32_t s0 = 3 * t + k;
      for (int32_t a = soup.fan_next[s0]; a >= 0 && a != s0; a = soup.fan_next[a]) {
        int32_t ti = tess_of[a / 3];
        if (ti < 0) continue;
        const auto& other = fo[ti].need[a % 3];
        need[k].insert(need[k].end(), other.begin(), other.end());
      }
      sort_unique(need[k]);
    }
    std::vector<int32_t> ess_pts;
    for (const Ess& e : o.ess) {
      ess_pts.push_back(e.p);
      ess_pts.push_back(e.q);
    }
    sort_unique(ess_pts);
    // can the first tessellation be written as it is? (not when segments were left out of
    // it: pass B then makes the same triangles as without leaving them out)
    bool direct = o.pseudo == 0 && ft.dropped.empty();
    if (direct) {
      for (const SubTri& s : ft.tris) {
        for (int e = 0; e < 3 && direct; ++e) {
          int32_t p = s.v[e];
          if (pts.is_input(p)) continue;  // a corner
          int k = edge_of_point(soup, pts, t, p);
          const auto& pool = k >= 0 ? need[k] : ess_pts;
          if (!std::binary_search(pool.begin(), pool.end(), p)) direct = false;
        }
        if (!direct) break;
      }
    }
    if (direct) {
      for (size_t j = 0; j < ft.tris.size(); ++j) emit(o.tris, ft.tris[j].v, dec[j]);
      return;
    }
    // pass B: only the essential pieces and the needed points
    o.retess = true;
    TessInput in;
    in.axis = ft.axis;
    in.face = t;
    in.collinear = collinear;
    const int32_t* c = soup.tv(t);
    for (int k = 0; k < 3; ++k) in.corner[k] = c[k];
    in.points = ess_pts;
    for (int k = 0; k < 3; ++k) in.points.insert(in.points.end(), need[k].begin(), need[k].end());
    sort_unique(in.points);
    for (const Ess& e : o.ess) in.cons.push_back({std::min(e.p, e.q), std::max(e.p, e.q), 0});
    // (in a canonical order: the triangles do not depend on how the first tessellation ran)
    std::sort(in.cons.begin(), in.cons.end(),
              [](const TessInput::Con& x, const TessInput::Con& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    for (int32_t p : in.points) {
      auto it = std::lower_bound(ft.pids.begin(), ft.pids.end(), p);
      in.lines.push_back(it != ft.pids.end() && *it == p ? ft.plines[it - ft.pids.begin()] : no_lines());
    }
    std::vector<SubTri> bt;
    tessellate_face(pts, in, bt);
    std::vector<int8_t> bd(bt.size(), -1);
    std::vector<int32_t> stack;
    auto assign = [&](int32_t j, int8_t d) {
      if (bd[j] == d) return;
      if (bd[j] >= 0) {
        throw InternalError("output: conflicting decisions in a re-tessellated face");
      }
      bd[j] = d;
      stack.push_back(j);
    };
    if (o.ess.empty()) {
      int8_t d = dec[0];
      for (int8_t x : dec)
        if (x != d) throw InternalError("output: non-uniform face without essential pieces");
      for (size_t j = 0; j < bt.size(); ++j) assign(static_cast<int32_t>(j), d);
    } else {
      std::vector<std::array<int32_t, 3>> dir;  // (p, q, tri) for each directed edge
      for (size_t j = 0; j < bt.size(); ++j)
        for (int e = 0; e < 3; ++e) dir.push_back({bt[j].v[e], bt[j].v[(e + 1) % 3], static_cast<int32_t>(j)});
      std::sort(dir.begin(), dir.end());
      auto find = [&](int32_t p, int32_t q) {
        auto it = std::lower_bound(dir.begin(), dir.end(), std::array<int32_t, 3>{p, q, -1});
        if (it == dir.end() || (*it)[0] != p || (*it)[1] != q)
          throw InternalError("output: essential piece missing after re-tessellation");
        return (*it)[2];
      };
      for (const Ess& e : o.ess) {
        assign(find(e.p, e.q), e.left);
        assign(find(e.q, e.p), e.right);
      }
    }
    while (!stack.empty()) {
      int32_t j = stack.back();
      stack.pop_back();
      for (int e = 0; e < 3; ++e)
        if (bt[j].tag[e] == kTagPlain) assign(bt[j].nb[e], bd[j]);
    }
    for (size_t j = 0; j < bt.size(); ++j) {
      if (bd[j] < 0) throw InternalError("output: unclassified triangle after re-tessellation");
      emit(o.tris, bt[j].v, bd[j]);
    }
  }, 8);

  tris.assign(nfaces, {});
  for (int64_t fi = 0; fi < nfaces; ++fi) {
    FaceOut& o = fo[fi];
    stats.essential_pieces += static_cast<int64_t>(o.ess.size());
    stats.pseudo_pieces += o.pseudo;
    stats.retessellated_faces += o.retess;
    tris[fi].swap(o.tris);
  }
}

void assemble_output(const Soup& soup, const PointTable& pts, const std::vector<int32_t>& tess_of,
                     const std::vector<FaceTess>& tess, const ClassifyOutput& cls,
                     std::vector<double>& V, std::vector<int64_t>& F, OutputStats& stats,
                     int threads) {
  std::vector<std::vector<std::array<int32_t, 3>>> ftris;
  prune_faces(soup, pts, tess_of, tess, cls, ftris, stats, threads);
  // 4. assembly, in triangle order
  VertexWriter vw(pts, V, F);
  for (int32_t t = 0; t < soup.n_tris(); ++t) {
    int32_t ti = tess_of[t];
    if (ti < 0) {
      int8_t d = cls.face_decision[t];
      if (d == kDiscard) continue;
      const int32_t* v = soup.tv(t);
      int32_t w[3] = {v[0], d == kKeep ? v[1] : v[2], d == kKeep ? v[2] : v[1]};
      vw.tri(w[0], w[1], w[2]);
      continue;
    }
    for (const auto& tr : ftris[ti]) vw.tri(tr[0], tr[1], tr[2]);
  }
  stats.out_triangles = static_cast<int64_t>(F.size() / 3);
  stats.out_vertices = static_cast<int64_t>(V.size() / 3);
}

}  // namespace ncsg
