#include "intersect.hpp"

#include <algorithm>
#include <sstream>

#include "parallel.hpp"
#include "tritri.hpp"

namespace ncsg {

namespace {

int shared_vertices(const Soup& s, int32_t a, int32_t b) {
  int shared = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) shared += s.tv(a)[i] == s.tv(b)[j];
  return shared;
}
bool share_edge(const Soup& s, int32_t a, int32_t b) { return shared_vertices(s, a, b) >= 2; }

// Two faces of a self-intersecting primitive sharing one vertex v and crossing: their
// intersection is a segment from v (an input point) to an edge-plane point, or between two
// edge-plane points (the closed intersection, tri_tri_general); coplanar pieces are left to
// the general path. Returns whether there is a segment (ends: point keys, Input for v).
bool vertex_pair_segment(const Soup& soup, int32_t a, int32_t b, PointKey end[2]) {
  GSeg g[8];
  int n = tri_tri_general(soup, a, b, g);
  if (n == 0) return false;
  if (n != 2 || g[0].cut.tri < 0) {
    std::ostringstream s;
    s << "faces " << soup.tri_orig[a] << " and " << soup.tri_orig[b] << " of "
      << soup.who(soup.tri_prim[a]) << " overlap in their plane at a shared vertex; not supported yet";
    throw UnsupportedError(s.str());
  }
  const GEnd* e[2] = {&g[0].p, &g[0].q};
  for (int k = 0; k < 2; ++k) {
    if (e[k]->kind == 0) end[k] = PointKey{static_cast<uint8_t>(PKind::Input), e[k]->a, 0, 0};
    else end[k] = PointKey{static_cast<uint8_t>(PKind::LPI), e[k]->a, e[k]->b, e[k]->c};
  }
  return true;
}

std::string face_of(const Soup& s, int32_t t) {
  std::ostringstream o;
  o << s.who(s.tri_prim[t]) << " (face " << s.tri_orig[t] << ")";
  return o.str();
}

}  // namespace

void compute_intersections(const Soup& soup, const std::vector<std::pair<int32_t, int32_t>>& pairs,
                           PointTable& pts, Intersections& out, IntersectStats& stats,
                           int threads, const std::vector<uint8_t>* trimmed,
                           const std::vector<uint8_t>* winding, const KillGrid* kills) {
  const int32_t nt = soup.n_tris();
  stats.candidate_pairs = static_cast<int64_t>(pairs.size());
  // Only the pairs that meet are kept (most candidate pairs do not): per chunk of pairs, in
  // pair order, so the result does not depend on the threads.
  constexpr int64_t kChunk = 4096;
  const int64_t npairs = static_cast<int64_t>(pairs.size());
  std::vector<std::vector<std::pair<int64_t, TTResult>>> met((npairs + kChunk - 1) / kChunk);
  struct VSeg {
    int64_t pair;
    PointKey end[2];
  };
  std::vector<std::vector<VSeg>> vmet(met.size());  // segments from a shared vertex
  parallel_for(static_cast<int64_t>(met.size()), threads, [&](int64_t c) {
    for (int64_t i = c * kChunk; i < std::min(npairs, (c + 1) * kChunk); ++i) {
      auto [a, b] = pairs[i];
      if (winding && soup.tri_prim[a] == soup.tri_prim[b] && shared_vertices(soup, a, b) == 1) {
        VSeg v{i, {}};
        if (vertex_pair_segment(soup, a, b, v.end)) vmet[c].push_back(v);
        continue;
      }
      TTResult r = tri_tri_csg(soup, a, b);
      if (r.kind == TTKind::Coplanar) {
        std::ostringstream s;
        s << "coplanar overlapping faces between " << face_of(soup, a) << " and " << face_of(soup, b)
          << ": not supported yet";
        throw UnsupportedError(s.str());
      }
      if (r.kind == TTKind::Degenerate) {
        std::ostringstream s;
        s << "degenerate intersection between " << face_of(soup, a) << " and " << face_of(soup, b)
          << ": " << r.why << "; not supported yet";
        throw UnsupportedError(s.str());
      }
      if (r.kind != TTKind::None) met[c].push_back({i, r});
    }
  });

  // segments, in pair order
  out.segs.clear();
  struct EndRef {
    PointKey key;
    int32_t slot;  // 2 * segment + end
  };
  std::vector<EndRef> ends;
  for (const auto& chunk : met)
    for (const auto& [i, r] : chunk) {
      stats.point_contacts += r.kind == TTKind::Point;
      stats.edge_contacts += r.kind == TTKind::EdgeTouch;
      if (r.kind != TTKind::Segment) continue;
      int32_t sid = static_cast<int32_t>(out.segs.size());
      Segment sg{pairs[i].first, pairs[i].second, {-1, -1}};
      out.segs.push_back(sg);
      for (int k = 0; k < 2; ++k) {
        const TTEnd& e = r.end[k];
        PointKey key{static_cast<uint8_t>(PKind::LPI), e.u, e.v, e.edge_of_first ? sg.g : sg.f};
        ends.push_back({key, 2 * sid + k});
      }
    }
  std::vector<std::vector<std::pair<int64_t, TTResult>>>().swap(met);
  for (const auto& chunk : vmet)
    for (const VSeg& v : chunk) {
      int32_t sid = static_cast<int32_t>(out.segs.size());
      out.segs.push_back(Segment{pairs[v.pair].first, pairs[v.pair].second, {-1, -1}});
      for (int k = 0; k < 2; ++k) {
        if (v.end[k].kind == static_cast<uint8_t>(PKind::Input)) out.segs[sid].p[k] = v.end[k].a;
        else ends.push_back({v.end[k], 2 * sid + k});
      }
    }
  stats.intersecting_pairs = static_cast<int64_t>(out.segs.size());
  // (slots are unique: a total order)
  parallel_sort(ends, threads, [](const EndRef& x, const EndRef& y) {
    return x.key == y.key ? x.slot < y.slot : x.key < y.key;
  });
  std::vector<PointKey> keys;
  std::vector<int32_t> run_len, run_first;
  for (size_t i = 0; i < ends.size(); ++i) {
    if (i == 0 || !(ends[i].key == ends[i - 1].key)) {
      keys.push_back(ends[i].key);
      run_len.push_back(0);
      run_first.push_back(ends[i].slot);
    }
    ++run_len.back();
    out.segs[ends[i].slot / 2].p[ends[i].slot % 2] = pts.size() + static_cast<int32_t>(keys.size()) - 1;
  }
  // Whether the pair of faces (m, o) of different primitives was not tested: both dead
  // (trim.hpp), or, with live boxes, not needed (KillGrid::pair_needed: where they could meet
  // neither primitive matters).
  const bool live = kills && kills->has_live();
  auto untested = [&](int32_t m, int32_t o) {
    if (soup.tri_prim[m] == soup.tri_prim[o]) return false;
    if (live) return !kills->pair_needed(soup, m, o);
    return trimmed && (*trimmed)[m] && (*trimmed)[o];
  };
  // An edge-plane point is shared by the faces on the edge: it ends exactly as many segments
  // as the edge has faces (two on a manifold edge, more on a non-manifold one, one if the edge
  // lost its partner face next to a dropped zero-area triangle).
  auto faces_on_edge = [&](const PointKey& k, int32_t seg) {
    for (int32_t t : {out.segs[seg].f, out.segs[seg].g}) {
      const int32_t* v = soup.tv(t);
      for (int i = 0; i < 3; ++i) {
        int32_t a = v[i], b = v[(i + 1) % 3];
        if (std::min(a, b) == k.a && std::max(a, b) == k.b) {
          // Faces across the edge whose pair with k.c was not tested have no segment
          // ending here.
          auto dropped = [&](int32_t slot) { return untested(slot / 3, k.c); };
          int32_t s0 = 3 * t + i, n = 1;
          for (int32_t x = soup.fan_next[s0]; x >= 0 && x != s0; x = soup.fan_next[x])
            n += !dropped(x);
          return n;
        }
      }
    }
    return 2;
  };
  for (size_t i = 0; i < keys.size(); ++i) {
    const PointKey& k = keys[i];
    if (run_len[i] == 2 && soup.nonmanifold_edges == 0) continue;
    if (run_len[i] == faces_on_edge(k, run_first[i] / 2)) continue;
    std::ostringstream s;
    s << "inconsistent intersection: the crossing of edge (" << k.a << ", " << k.b
      << ") with the plane of " << face_of(soup, k.c) << " ends " << run_len[i]
      << " segments instead of 2 (a degenerate configuration); not supported yet";
    throw UnsupportedError(s.str());
  }
  // The faces around an edge must split it at the same points (the flood fill matches edge
  // pieces across it): a face whose pair with k.c was not tested gets the edge-plane point
  // anyway, on its edge without a segment (edge_begin / edge_list).
  std::vector<std::pair<int32_t, int32_t>> extra;  // (face, point id)
  if (live) {
    std::vector<int32_t> owners;
    for (size_t i = 0, e0 = 0; i < keys.size(); e0 += run_len[i], ++i) {
      const PointKey& k = keys[i];
      owners.clear();
      int32_t s0 = -1;
      for (size_t h = e0; h < e0 + run_len[i]; ++h) {
        const Segment& sg = out.segs[ends[h].slot / 2];
        for (int32_t t : {sg.f, sg.g}) {
          const int32_t* v = soup.tv(t);
          for (int j = 0; j < 3; ++j)
            if (std::min(v[j], v[(j + 1) % 3]) == k.a && std::max(v[j], v[(j + 1) % 3]) == k.b) {
              owners.push_back(t);
              s0 = 3 * t + j;
            }
        }
      }
      if (s0 < 0) continue;
      for (int32_t x = soup.fan_next[s0]; x >= 0 && x != s0; x = soup.fan_next[x])
        if (std::find(owners.begin(), owners.end(), x / 3) == owners.end())
          extra.push_back({x / 3, pts.size() + static_cast<int32_t>(i)});
      if (soup.fan_next[s0] < 0 && soup.adj[s0] >= 0 &&
          std::find(owners.begin(), owners.end(), soup.adj[s0] / 3) == owners.end())
        extra.push_back({soup.adj[s0] / 3, pts.size() + static_cast<int32_t>(i)});
    }
    std::sort(extra.begin(), extra.end());
    extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
  }
  stats.edge_points_added = static_cast<int64_t>(extra.size());
  out.edge_begin.assign(nt + 1, 0);
  for (const auto& x : extra) ++out.edge_begin[x.first + 1];
  for (int32_t t = 0; t < nt; ++t) out.edge_begin[t + 1] += out.edge_begin[t];
  out.edge_list.resize(extra.size());
  for (size_t i = 0; i < extra.size(); ++i) out.edge_list[i] = extra[i].second;
  pts.append(keys, threads);

  // per-face segment lists
  out.seg_begin.assign(nt + 1, 0);
  for (const Segment& s : out.segs) {
    ++out.seg_begin[s.f + 1];
    ++out.seg_begin[s.g + 1];
  }
  for (int32_t t = 0; t < nt; ++t) out.seg_begin[t + 1] += out.seg_begin[t];
  out.seg_list.assign(out.seg_begin[nt], 0);
  {
    std::vector<int32_t> fill(out.seg_begin.begin(), out.seg_begin.end() - 1);
    for (int32_t i = 0; i < static_cast<int32_t>(out.segs.size()); ++i) {
      out.seg_list[fill[out.segs[i].f]++] = i;
      out.seg_list[fill[out.segs[i].g]++] = i;
    }
  }
  // pseudo-intersections known from the grid (segments of two primitives on live faces)
  out.drop.clear();
  if (kills && !kills->empty()) {
    out.drop.assign(out.segs.size(), 0);
    std::vector<int64_t> ndrop(out.segs.size(), 0);
    parallel_for(static_cast<int64_t>(out.segs.size()), threads, [&](int64_t i) {
      const Segment& s = out.segs[i];
      const int32_t pf = soup.tri_prim[s.f], pg = soup.tri_prim[s.g];
      if (pf == pg) return;  // (self-intersections: the face's own winding number)
      Box a = pts.box_any(s.p[0]), b = pts.box_any(s.p[1]);
      uint8_t d = 0;
      if (!(trimmed && (*trimmed)[s.f]) && kills->segment_killed(soup, pf, a, b, s.f, s.g)) d |= 1;
      if (!(trimmed && (*trimmed)[s.g]) && kills->segment_killed(soup, pg, a, b, s.f, s.g)) d |= 2;
      out.drop[i] = d;
    }, 256);
    for (uint8_t d : out.drop) stats.dropped_segments += (d & 1) + (d >> 1);
  }
  // the segment between faces m and x, or -1
  auto seg_between = [&](int32_t m, int32_t x) {
    for (int32_t i = out.seg_begin[m]; i < out.seg_begin[m + 1]; ++i)
      if (out.other_face(out.seg_list[i], m) == x) return out.seg_list[i];
    return -1;
  };

  out.intersected.clear();
  for (int32_t t = 0; t < nt; ++t)
    if (out.seg_begin[t + 1] > out.seg_begin[t] || out.edge_begin[t + 1] > out.edge_begin[t])
      out.intersected.push_back(t);
  stats.intersected_faces = static_cast<int64_t>(out.intersected.size());

  // crossings of segments of different primitives (or of faces of a self-intersecting
  // primitive) inside each intersected face
  std::vector<std::vector<PointKey>> face_cross(out.intersected.size());
  parallel_for(static_cast<int64_t>(out.intersected.size()), threads, [&](int64_t fi) {
    int32_t f = out.intersected[fi];
    int32_t b = out.seg_begin[f], e = out.seg_begin[f + 1];
    if (e - b < 2) return;
    std::vector<Box> boxes(e - b);
    for (int32_t i = b; i < e; ++i) {
      const Segment& s = out.segs[out.seg_list[i]];
      Box bx = pts.box_any(s.p[0]);
      bx.add(pts.box_any(s.p[1]));
      boxes[i - b] = bx;
    }
    for (int32_t i = b; i < e; ++i) {
      int32_t si = out.seg_list[i];
      if (out.dropped_on(si, f)) continue;
      int32_t gi = out.other_face(si, f);
      int32_t qi = soup.tri_prim[gi];
      for (int32_t j = i + 1; j < e; ++j) {
        int32_t sj = out.seg_list[j];
        if (out.dropped_on(sj, f)) continue;
        int32_t gj = out.other_face(sj, f);
        // (two faces of a clean primitive meet only along their shared edges; those of a
        // self-intersecting one, `winding`, may cross each other, unless they share an edge)
        if (soup.tri_prim[gj] == qi && !(winding && (*winding)[qi] && !share_edge(soup, gi, gj)))
          continue;
        if (!boxes[i - b].overlaps(boxes[j - b])) continue;
        const Segment& A = out.segs[si];
        const Segment& B = out.segs[sj];
        // (segments of one self-intersecting primitive from a common vertex meet only there)
        if (A.p[0] == B.p[0] || A.p[0] == B.p[1] || A.p[1] == B.p[0] || A.p[1] == B.p[1]) continue;
        int a1 = side_of_plane(pts, gj, A.p[0]), b1 = side_of_plane(pts, gj, A.p[1]);
        if (a1 * b1 > 0) continue;
        int a2 = side_of_plane(pts, gi, B.p[0]), b2 = side_of_plane(pts, gi, B.p[1]);
        if (a2 * b2 > 0) continue;
        if (a1 == 0 || b1 == 0 || a2 == 0 || b2 == 0) {
          std::ostringstream s;
          s << "degenerate intersection on " << face_of(soup, f) << ": the intersection curves with "
            << face_of(soup, gi) << " and " << face_of(soup, gj)
            << " touch (four faces through one point); not supported yet";
          throw UnsupportedError(s.str());
        }
        int32_t t3[3] = {f, gi, gj};
        std::sort(t3, t3 + 3);
        face_cross[fi].push_back(PointKey{static_cast<uint8_t>(PKind::TPI), t3[0], t3[1], t3[2]});
      }
    }
  }, 16);

  struct CrossRef {
    PointKey key;
    int32_t face;
  };
  std::vector<CrossRef> cr;
  for (size_t fi = 0; fi < face_cross.size(); ++fi)
    for (const PointKey& k : face_cross[fi]) cr.push_back({k, out.intersected[fi]});
  // (equal elements are indistinguishable: the order does not depend on the schedule)
  parallel_sort(cr, threads, [](const CrossRef& x, const CrossRef& y) {
    return x.key == y.key ? x.face < y.face : x.key < y.key;
  });
  std::vector<PointKey> tkeys;
  std::vector<int32_t> cross_id(cr.size());
  for (size_t i = 0; i < cr.size(); ++i) {
    if (i == 0 || !(cr[i].key == cr[i - 1].key)) tkeys.push_back(cr[i].key);
    cross_id[i] = pts.size() + static_cast<int32_t>(tkeys.size()) - 1;
  }
  // Each crossing lies on exactly its three faces, where both its segments are inserted: a face
  // m misses it only when one of them is absent there -- its pair trimmed (two dead faces,
  // trim.hpp) or the segment dropped on m as a pseudo-intersection (drop).
  auto expected_on = [&](int32_t m, int32_t x, int32_t y) {
    for (int32_t o : {x, y}) {
      int32_t s = seg_between(m, o);
      if (s < 0 && untested(m, o)) return false;
      if (s >= 0 && out.dropped_on(s, m)) return false;
    }
    return true;
  };
  for (size_t i = 0, j; i < cr.size(); i = j) {
    j = i;
    while (j < cr.size() && cr[j].key == cr[i].key) ++j;
    if (j - i == 3) continue;
    const PointKey& k = cr[i].key;
    bool ok = true;
    for (int32_t m : {k.a, k.b, k.c}) {
      bool found = false;
      for (size_t h = i; h < j; ++h) found |= cr[h].face == m;
      int32_t x = m == k.a ? k.b : k.a, y = m == k.c ? k.b : k.c;
      if (!found && expected_on(m, x, y)) ok = false;
    }
    if (ok) continue;
    std::ostringstream s;
    s << "inconsistent intersection: the crossing of the planes of " << face_of(soup, k.a)
      << ", " << face_of(soup, k.b) << " and " << face_of(soup, k.c)
      << " was found on " << (j - i) << " of its 3 faces (a degenerate configuration); not supported yet";
    throw UnsupportedError(s.str());
  }
  stats.crossings = static_cast<int64_t>(tkeys.size());
  pts.append(tkeys, threads);
  out.cross_begin.assign(nt + 1, 0);
  for (const CrossRef& c : cr) ++out.cross_begin[c.face + 1];
  for (int32_t t = 0; t < nt; ++t) out.cross_begin[t + 1] += out.cross_begin[t];
  out.cross_list.assign(cr.size(), 0);
  {
    std::vector<int32_t> fill(out.cross_begin.begin(), out.cross_begin.end() - 1);
    // keep each face's crossings sorted by point id (cr is sorted by key = by id)
    for (size_t i = 0; i < cr.size(); ++i) out.cross_list[fill[cr[i].face]++] = cross_id[i];
  }
}

}  // namespace ncsg
