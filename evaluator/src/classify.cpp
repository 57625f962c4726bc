#include "classify.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <deque>
#include <functional>
#include <iterator>
#include <numeric>
#include <sstream>
#include <type_traits>
#include <unordered_map>

#include "parallel.hpp"
#include "predicates.hpp"

namespace ncsg {

int32_t FaceTess::find_piece(int k, int32_t p, int32_t q) const {
  std::array<int32_t, 4> key{k, std::min(p, q), std::max(p, q), -1};
  auto it = std::lower_bound(bpieces.begin(), bpieces.end(), key);
  if (it == bpieces.end() || (*it)[0] != key[0] || (*it)[1] != key[1] || (*it)[2] != key[2])
    return -1;
  return (*it)[3];
}

void FaceTess::index_boundary_pieces() {
  bpieces.clear();
  for (size_t j = 0; j < tris.size(); ++j) {
    const SubTri& s = tris[j];
    for (int e = 0; e < 3; ++e)
      if (is_boundary_tag(s.tag[e])) {
        int32_t p = s.v[e], q = s.v[(e + 1) % 3];
        bpieces.push_back({boundary_edge_of(s.tag[e]), std::min(p, q), std::max(p, q),
                           static_cast<int32_t>(j)});
      }
  }
  std::sort(bpieces.begin(), bpieces.end());
}

namespace {

int orient2d_loose(int k, const double* a, const double* b, LoosePoint& P, const MakeFiner& mk) {
  if (P.is_explicit) return orient2d_axis(k, a, b, P.xyz);
  int r = sign_of(orient2d_h_expr(k, hp_input<Interval>(a), hp_input<Interval>(b), P.iv));
  if (r != kUncertain) return r;
  return loose_finer_sign(P, mk, [&](const auto& h) {
    using T = std::decay_t<decltype(h.v[0])>;
    return orient2d_h_expr(k, hp_input<T>(a), hp_input<T>(b), h);
  });
}

void ray_direction(int i, double d[3]) {
  // a deterministic, irrational-looking sequence of unit vectors
  double z = 1.0 - 2.0 * std::fmod(0.6180339887498949 * (i + 1) + 0.1234567, 1.0);
  double th = 2.399963229728653 * (i + 1) + 0.7071;
  double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  d[0] = r * std::cos(th);
  d[1] = r * std::sin(th);
  d[2] = z;
}

struct Ctx {
  const ClassifyInput& in;
  Box world;
  double reach;  // ray length: far outside every box
  double slack;  // box filter slack
};

enum ShootResult { kShootOk, kShootBadOrigin };

// The general path: the origin lies on face `face` (global id) of P with corners `corners`.
// Every primitive Q is reported with its winding number at the origin along the ray (the
// signed count of crossings, faces containing the origin left out) and, when triangles of Q
// coplanar with the face contain the origin (coplanar contacts, P's own face included when
// P itself is ray-tested), their net orientation relative to the face (+1 per triangle of the
// same orientation, -1 per opposite one) and the smallest of their ids not dead (trim.hpp).
// q_side: the side of the face's plane the ray leaves to (+1 front, -1 behind).
struct CopHit {
  int32_t prim, wind, net, min_tri;
  bool on;
};
struct CopQuery {
  const int32_t* corners = nullptr;
  int32_t face = -1;
  bool self = false;  // ray-test P's own surface too (its winding number is needed)
  int q_side = 0;
  std::vector<CopHit> hits;
};

// The ordinary path with self-intersecting primitives (ClassifyInput::winding): their labels
// are winding numbers, reported in W as (primitive, winding number) for the nonzero ones,
// sorted; P's own (if it self-intersects) is the one just in front of its face `face`, which
// the ray leaves out. S keeps the clean primitives of odd parity.
struct WindQuery {
  int32_t face = -1;
  std::vector<std::pair<int32_t, int32_t>> W;
};

// Whether triangle t (corners a, b, c) lies in the plane of face `face` (corners f). Exactly
// coplanar triangles abound along the rays of coplanar scenes, and each costs three exact
// zeros of orient3d: certified first without predicates, by the plane classes or by all six
// points sharing one coordinate (an axis-parallel plane).
bool coplanar_with_face(const ClassifyInput& in, int32_t t, int32_t face, const double* a,
                        const double* b, const double* c, const int32_t* f) {
  if (in.plane_class && (*in.plane_class)[t] == (*in.plane_class)[face]) return true;
  const Soup& soup = *in.soup;
  const double *p = soup.vp(f[0]), *q = soup.vp(f[1]), *r = soup.vp(f[2]);
  const double* six[6] = {a, b, c, p, q, r};
  if (shared_coordinate(six, 6) >= 0) return true;
  return orient3d(a, b, c, p) == 0 && orient3d(a, b, c, q) == 0 && orient3d(a, b, c, r) == 0;
}

ShootResult shoot(const Ctx& c, int32_t P, LoosePoint& o, const MakeFiner& mk,
                  std::vector<int32_t>& S, ClassifyStats& st, CopQuery* cq = nullptr,
                  WindQuery* wq = nullptr) {
  const std::vector<uint8_t>* wflags = c.in.winding;
  const Soup& soup = *c.in.soup;
  S.clear();
  if (cq) cq->hits.clear();
  // The walk over each candidate's tree follows the segment from oa (the middle of the
  // origin's box) to q, every box grown by the slack: it meets every triangle the ray from
  // the exact origin meets only while oa lies within the slack of that origin. A sample among
  // nearly parallel planes (W near zero) has an interval box far wider than that (seen: a
  // box centre 700 units from its point, the ray then missing the triangles beside it): its
  // box is then the exact origin's rounding.
  Box ob;
  bool boxed = quotient_box(o.iv, ob);
  for (int k = 0; k < 3 && boxed; ++k)
    if (!(ob.hi[k] - ob.lo[k] <= c.slack)) boxed = false;
  if (!boxed) {
    if (!o.has_exact) mk(o, true);
    double a[3];
    exact_approx(o.ex, a);
    ob = ulps_around(a);
  }
  std::vector<int32_t> cand;
  const auto& nb_begin = *c.in.nb_begin;
  const auto& nb_list = *c.in.nb_list;
  for (int32_t i = nb_begin[P]; i < nb_begin[P + 1]; ++i) {
    int32_t Q = nb_list[i];
    if (soup.prim_box[Q].overlaps(ob)) cand.push_back(Q);
  }
  if (cq && cq->self) cand.push_back(P);
  if (wq) {
    wq->W.clear();
    if ((*wflags)[P]) cand.push_back(P);
  }
  if (cand.empty()) return kShootOk;
  double oa[3];
  for (int k = 0; k < 3; ++k) oa[k] = 0.5 * (ob.lo[k] + ob.hi[k]);
  // The first directions tried in the order of their length inside the candidates' boxes
  // (a ray's cost is the tree nodes it passes near, so the shortest way out first; any
  // direction gives the same labels, only degenerate ones are retried)
  constexpr int kSorted = 8;
  int order[kSorted];
  {
    double cost[kSorted];
    for (int a = 0; a < kSorted; ++a) {
      double d[3];
      ray_direction(a, d);
      cost[a] = 0;
      for (int32_t Q : cand) cost[a] += soup.prim_box[Q].exit_length(oa, d);
      order[a] = a;
    }
    std::stable_sort(order, order + kSorted, [&](int x, int y) { return cost[x] < cost[y]; });
  }
  for (int attempt = 0; attempt < 64; ++attempt) {
    double d[3], q[3];
    ray_direction(attempt < kSorted ? order[attempt] : attempt, d);
    for (int k = 0; k < 3; ++k) q[k] = oa[k] + c.reach * d[k];
    bool retry = false, bad = false;
    S.clear();
    if (cq) {
      cq->hits.clear();
      const int32_t* f = cq->corners;
      cq->q_side = orient3d(soup.vp(f[0]), soup.vp(f[1]), soup.vp(f[2]), q);
      if (cq->q_side == 0) {  // the ray lies in the face's plane
        ++st.ray_retries;
        continue;
      }
    }
    int own_side = 0;  // the side of P's face the ray leaves to (when P is ray-tested)
    if (wq) {
      wq->W.clear();
      if ((*wflags)[P]) {
        const int32_t* f = soup.tv(wq->face);
        own_side = orient3d(soup.vp(f[0]), soup.vp(f[1]), soup.vp(f[2]), q);
        if (own_side == 0) {
          ++st.ray_retries;
          continue;
        }
      }
    }
    for (int32_t Q : cand) {
      // parity: the ordinary path's labels; wind, net, min_tri: the general path's
      int parity = 0, wind = 0, net = 0;
      int32_t min_tri = INT32_MAX;
      bool on = false;
      (*c.in.bvhs)[Q].query_segment(oa, q, c.slack, [&](int32_t t) {
        if (retry || bad) return;
        if (wq && t == wq->face) return;  // the origin's own face
        const int32_t* v = soup.tv(t);
        const double *a = soup.vp(v[0]), *b = soup.vp(v[1]), *cc = soup.vp(v[2]);
        // (general path: the origin lies on its face, so on the plane of every triangle
        // coplanar with that face -- decided on input points, without the origin's exact
        // coordinates, which an interval never proves to be on a plane)
        const int32_t* f = cq ? cq->corners : nullptr;
        const bool coplanar_face = f && coplanar_with_face(c.in, t, cq->face, a, b, cc, f);
        int so = coplanar_face ? 0 : side_of_plane_loose(a, b, cc, o, mk);
        int sq = orient3d(a, b, cc, q);
        if (so == 0) {
          int k = dominant_axis(a, b, cc);
          int s = orient2d_axis(k, a, b, cc);
          int e1 = orient2d_loose(k, a, b, o, mk) * s, e2 = orient2d_loose(k, b, cc, o, mk) * s,
              e3 = orient2d_loose(k, cc, a, o, mk) * s;
          if (e1 >= 0 && e2 >= 0 && e3 >= 0) {  // the origin is on Q's surface
            // (on the boundary of a coplanar triangle the origin would be counted on both
            // triangles of an edge: another sample point is taken)
            if (coplanar_face && e1 > 0 && e2 > 0 && e3 > 0) {
              bool same = orient2d_axis(k, soup.vp(f[0]), soup.vp(f[1]), soup.vp(f[2])) * s > 0;
              net += same ? 1 : -1;
              // (a dead triangle, trim.hpp, is never output, so it is not the copy that is:
              // were every coincident copy dead, no boundary would be there at all -- the
              // membership would depend on none of their primitives)
              if (!(*c.in.dead)[t]) min_tri = std::min(min_tri, t);
              on = true;
            } else {
              bad = true;
            }
          } else if (sq == 0) {
            retry = true;
          }
          return;
        }
        if (sq == 0) {
          retry = true;
          return;
        }
        if (so == sq) return;
        int e1 = orient3d_loose(o, q, a, b, mk), e2 = orient3d_loose(o, q, b, cc, mk),
            e3 = orient3d_loose(o, q, cc, a, mk);
        if ((e1 > 0 && e2 > 0 && e3 > 0) || (e1 < 0 && e2 < 0 && e3 < 0)) {
          parity ^= 1;
          wind -= so;  // leaving from behind the face (its inside): +1
          return;
        }
        bool pos = e1 > 0 || e2 > 0 || e3 > 0, neg = e1 < 0 || e2 < 0 || e3 < 0;
        if (pos && neg) return;  // misses
        retry = true;            // through an edge or a vertex
      });
      if (bad) return kShootBadOrigin;
      if (retry) break;
      if (cq) {
        if (on || wind != 0) cq->hits.push_back({Q, wind, net, min_tri, on});
      } else if (wq && (*wflags)[Q]) {
        // P's own: the ray's count is the winding number on the side it leaves to; in
        // front of the face it is one less than behind
        if (Q == P && own_side < 0) wind -= 1;
        if (wind != 0) wq->W.push_back({Q, wind});
      } else if (parity) {
        S.push_back(Q);
      }
    }
    if (!retry) {
      ++st.rays;
      st.explicit_rays += o.is_explicit;
      if (wq) std::sort(wq->W.begin(), wq->W.end());
      return kShootOk;
    }
    ++st.ray_retries;
  }
  throw InternalError("ray shooting: no direction avoids every edge and vertex");
}

constexpr int32_t kUnusedAtom = -2;

struct Group {
  int32_t lb, le;  // labels in the pool
  int32_t wb, we;  // winding numbers of the self-intersecting primitives in the wpool
  int32_t ub, ue;  // primitives whose labels are unknown here, in the upool (sorted)
  int8_t dec;
};

class PrimClassifier {
 public:
  PrimClassifier(const Ctx& c, int32_t P, ClassifyOutput& out, ClassifyStats& st)
      : c_(c), in_(c.in), soup_(*c.in.soup), P_(P), out_(out), st_(st) {}

  // The primitive's range and atoms; false (decisions written) if it meets no other primitive.
  bool setup() {
    tb_ = soup_.prim_tbegin[P_];
    int32_t te = soup_.prim_tbegin[P_ + 1];
    nf_ = te - tb_;
    ++st_.inter_groups;
    if (!(*in_.prim_active)[P_]) {
      ++st_.inactive_prims;
      ++st_.intra_groups;
      int8_t d = decide(nullptr, 0);
      for (int32_t t = tb_; t < te; ++t) out_.face_decision[t] = d;
      if (d == kDiscard) st_.faces_trimmed_early += nf_;
      return false;
    }
    atom_base_.assign(nf_, -1);
    natoms_ = nf_;
    for (int32_t i = 0; i < nf_; ++i) {
      int32_t tix = (*in_.tess_of)[tb_ + i];
      if (tix >= 0) {
        atom_base_[i] = natoms_;
        int32_t n = static_cast<int32_t>((*in_.tess)[tix].tris.size());
        natoms_ += n;
        atom_face_.insert(atom_face_.end(), n, i);
      }
    }
    return true;
  }

  void run() {
    if (!setup()) return;
    group_of_.assign(natoms_, -1);
    std::vector<int32_t> S;
    // (the atom ids of intersected faces themselves are unused: their sub-triangles are atoms)
    for (int32_t i = 0; i < nf_; ++i)
      if (atom_base_[i] >= 0 || (*in_.dead)[tb_ + i]) group_of_[i] = kUnusedAtom;
    for (int32_t seed = 0; seed < natoms_; ++seed) {
      if (group_of_[seed] >= 0 || group_of_[seed] == kUnusedAtom) continue;
      if (!shoot_from(seed, S)) continue;
      int32_t g = new_group(S.data(), static_cast<int>(S.size()), in_.winding ? &wq_.W : nullptr, {});
      flood(seed, g);
      // (an atom whose decision would depend on labels unknown across its segment waits: it
      // may still be reached across another segment with known labels, and spare a ray)
      while (!cands_.empty() || !deferred_.empty()) {
        const bool waited = cands_.empty();
        std::deque<Cand>& from = waited ? deferred_ : cands_;
        Cand cd = from.front();
        from.pop_front();
        if (group_of_[cd.atom] >= 0) {
          check_flip(cd.parent, group_of_[cd.atom], cd.q, cd.dw);
          continue;
        }
        toggled(cd.parent, cd.q, cd.dw, lab_, wlab_);
        const Group& par = groups_[cd.parent];
        unk_.assign(upool_.begin() + par.ub, upool_.begin() + par.ue);
        if (!waited && !unk_.empty() && undecided_across(cd)) {
          deferred_.push_back(cd);
          continue;
        }
        int32_t g2 = new_group(lab_.data(), static_cast<int>(lab_.size()), &wlab_, unk_);
        flood(cd.atom, g2);
      }
    }
    for (int32_t a = 0; a < natoms_; ++a)
      if (group_of_[a] == -1) {
        std::ostringstream s;
        s << soup_.who(P_) << ": could not classify a part of its surface (every sample point lies "
             "on another primitive's surface); not supported yet";
        throw UnsupportedError(s.str());
      }
    // write the decisions
    for (int32_t i = 0; i < nf_; ++i) {
      int32_t t = tb_ + i;
      if (atom_base_[i] < 0 && (*in_.dead)[t]) {
        out_.face_decision[t] = kDiscard;
        ++st_.faces_trimmed_early;
      } else if (atom_base_[i] < 0) {
        int8_t d = groups_[group_of_[i]].dec;
        out_.face_decision[t] = d;
        if (d == kDiscard) ++st_.faces_trimmed_early;
      } else {
        int32_t tix = (*in_.tess_of)[t];
        auto& dec = out_.sub_decision[tix];
        dec.resize((*in_.tess)[tix].tris.size());
        for (size_t j = 0; j < dec.size(); ++j) dec[j] = groups_[group_of_[atom_base_[i] + j]].dec;
      }
    }
    st_.intra_groups += static_cast<int64_t>(groups_.size());
  }

  // The general path (general.cpp): every intersection segment and every face edge of an
  // intersected face is a barrier; each group (connected across plain edges of a sub-face
  // tessellation, or across edges between non-intersected faces) gets its labels by its own
  // ray, with the primitives on whose surface it lies (coplanar faces) labelled by
  // orientation. The decision takes the points just in front of and just behind the atom:
  // a coplanar primitive with the same orientation is outside in front and inside behind,
  // one with the opposite orientation the reverse. Of coincident kept atoms only the one of
  // the lowest primitive is kept.
  // sample atoms per group tried, with each of the 4 sample points (origin())
  static constexpr int kSampleAtoms = 16;
  void run_general() {
    if (!setup()) return;
    const bool clean = !(in_.winding && (*in_.winding)[P_]);
    for (int b = 0; b < 2; ++b)
      forced_[b] = clean && in_.fixed_nodes ? &(*in_.fixed_nodes)[2 * static_cast<size_t>(P_) + b] : nullptr;
    std::vector<int8_t> dec(natoms_, -1);
    // (unused ids; dead faces, trim.hpp, are discarded whole and never seed or join a group)
    for (int32_t i = 0; i < nf_; ++i)
      if (atom_base_[i] >= 0 || (*in_.dead)[tb_ + i]) dec[i] = kDiscard;
    // the groups: atoms connected across plain edges (and face edges no surface lies on)
    std::vector<int32_t> gatoms, gbeg, gof(natoms_, -1);
    for (int32_t seed = 0; seed < natoms_; ++seed) {
      if (dec[seed] >= 0) continue;
      const int32_t g = static_cast<int32_t>(gbeg.size());
      const size_t b = gatoms.size();
      gbeg.push_back(static_cast<int32_t>(b));
      gatoms.push_back(seed);
      dec[seed] = kDiscard;  // visited
      gof[seed] = g;
      for (size_t h = b; h < gatoms.size(); ++h) {
        int32_t x = gatoms[h];
        auto visit = [&](int32_t y) {
          if (dec[y] < 0) {
            dec[y] = kDiscard;
            gof[y] = g;
            gatoms.push_back(y);
          }
        };
        if (x < nf_) {
          const int32_t* v = soup_.tv(tb_ + x);
          for (int k = 0; k < 3; ++k) {
            int32_t a = soup_.adj[3 * (tb_ + x) + k];
            if (a < 0) continue;
            if (atom_base_[a / 3 - tb_] < 0) visit(a / 3 - tb_);
            else visit_across(3 * (tb_ + x) + k, v[k], v[(k + 1) % 3], visit);
          }
        } else {
          int32_t i = face_of_atom(x);
          const SubTri& st = (*in_.tess)[(*in_.tess_of)[tb_ + i]].tris[x - atom_base_[i]];
          for (int e = 0; e < 3; ++e) {
            if (st.tag[e] == kTagPlain) visit(atom_base_[i] + st.nb[e]);
            else if (is_boundary_tag(st.tag[e]))
              visit_across(3 * (tb_ + i) + boundary_edge_of(st.tag[e]), st.v[e], st.v[(e + 1) % 3],
                           visit);
          }
        }
      }
    }
    const int32_t ng = static_cast<int32_t>(gbeg.size());
    gbeg.push_back(static_cast<int32_t>(gatoms.size()));
    const std::vector<uint8_t> gmixed = mixed_groups(gatoms, gbeg);
    st_.mixed_groups += std::count(gmixed.begin(), gmixed.end(), 1);
    // decisions: a group on a lower primitive's face is discarded (no ray); another shoots
    // its ray, and its labels are carried to the groups across its simple pieces
    // (kGeneralSimpleTag: exactly one other surface crosses there, transversally; P's own
    // winding numbers, self-intersecting or not, are the same on both sides)
    std::vector<int8_t> gdec(ng, -1);
    std::vector<GenLabels> glab(ng);
    std::vector<uint8_t> labelled(ng, 0);
    std::vector<int32_t> comp, S, queue;
    CopQuery cq;
    // (the groups that carry labels first: a mixed group is often labelled from one of them
    // without a ray of its own)
    std::vector<int32_t> seeds(ng);
    std::iota(seeds.begin(), seeds.end(), 0);
    std::stable_partition(seeds.begin(), seeds.end(), [&](int32_t g) { return !gmixed[g]; });
    for (int32_t g : seeds) {
      if (gdec[g] >= 0) continue;
      comp.assign(gatoms.begin() + gbeg[g], gatoms.begin() + gbeg[g + 1]);
      ++st_.intra_groups;
      if (covered_by_lower(comp)) {
        gdec[g] = kDiscard;
        ++st_.covered_groups;
        continue;
      }
      if (killed_group(comp)) {
        gdec[g] = kDiscard;
        ++st_.killed_groups;
        continue;
      }
      bool ok = false;
      for (int h = 0; h < 4 * kSampleAtoms && !ok; ++h) {
        const size_t j = h % kSampleAtoms;
        if (j >= comp.size()) continue;
        int32_t x = comp[j];
        LoosePoint o;
        MakeFiner mk;
        origin(x, o, mk, h / kSampleAtoms);
        cq.face = tb_ + (x < nf_ ? x : face_of_atom(x));
        cq.corners = soup_.tv(cq.face);
        cq.self = in_.winding && (*in_.winding)[P_];
        ok = shoot(c_, P_, o, mk, S, st_, &cq) == kShootOk;
      }
      if (!ok) {
        std::ostringstream s;
        s << soup_.who(P_) << ": could not classify a part of its surface (no sample point "
             "avoids the other surfaces); not supported yet";
        throw UnsupportedError(s.str());
      }
      glab[g] = labels_of(cq);
      labelled[g] = 1;
      gdec[g] = decide_labels(glab[g], cq.face);
      queue.assign(1, g);
      while (!queue.empty()) {
        int32_t h = queue.back();
        queue.pop_back();
        for (int32_t ai = gbeg[h]; ai < gbeg[h + 1]; ++ai) {
          int32_t x = gatoms[ai];
          if (x < nf_ || gmixed[h]) continue;  // (a mixed group's labels hold where sampled)
          int32_t i = face_of_atom(x);
          const SubTri& st = (*in_.tess)[(*in_.tess_of)[tb_ + i]].tris[x - atom_base_[i]];
          for (int e = 0; e < 3; ++e) {
            if (st.tag[e] < kGeneralSimpleTag) continue;
            int32_t h2 = gof[atom_base_[i] + st.nb[e]];
            if (h2 == h || (gdec[h2] >= 0 && !labelled[h2])) continue;  // (covered: no labels)
            GenLabels L = glab[h];
            const int32_t s = st.tag[e] - kGeneralSimpleTag;
            if (s < soup_.n_prims ? !toggle(L, s)
                                  : !step(L, soup_.tri_prim[s - soup_.n_prims],
                                          winding_step(i, st, e, s - soup_.n_prims)))
              continue;
            if (labelled[h2]) {
              if (!gmixed[h2] && !same_labels(L, glab[h2])) inconsistent();
              continue;
            }
            glab[h2] = std::move(L);
            labelled[h2] = 1;
            gdec[h2] = decide_labels(glab[h2], tb_ + i);
            ++st_.intra_groups;
            ++st_.carried_groups;
            queue.push_back(h2);
          }
        }
      }
    }
    for (int32_t g = 0; g < ng; ++g)
      for (int32_t ai = gbeg[g]; ai < gbeg[g + 1]; ++ai) dec[gatoms[ai]] = gdec[g];
    for (int32_t i = 0; i < nf_; ++i) {
      int32_t t = tb_ + i;
      if (atom_base_[i] < 0) {
        out_.face_decision[t] = dec[i];
      } else {
        int32_t tix = (*in_.tess_of)[t];
        auto& sd = out_.sub_decision[tix];
        sd.assign(dec.begin() + atom_base_[i], dec.begin() + atom_base_[i] + (*in_.tess)[tix].tris.size());
      }
    }
  }

 private:
  // Per group of the general path: whether it may hold a piece dropped as killed by the grid
  // (general.hpp; an atom's box meets the piece's), so points of different labels. Every
  // part of such a group has the decision its own labels give (a part next to the piece lies
  // in cells where P does not matter and nothing coincides with the face: discarded), so its
  // sampled or carried labels decide it, but hold only where they were found: it carries
  // none across its simple pieces, and labels carried to it are not compared.
  std::vector<uint8_t> mixed_groups(const std::vector<int32_t>& gatoms,
                                    const std::vector<int32_t>& gbeg) const {
    const int32_t ng = static_cast<int32_t>(gbeg.size()) - 1;
    std::vector<uint8_t> mixed(ng, 0);
    if (!in_.dropped_boxes) return mixed;
    // (a face with many dropped pieces gets a tree over their boxes, made on first use:
    // its atoms times its pieces would be quadratic)
    constexpr size_t kDropsScanned = 16;
    std::vector<Bvh> drop_tree(nf_);
    for (int32_t g = 0; g < ng; ++g)
      for (int32_t ai = gbeg[g]; ai < gbeg[g + 1] && !mixed[g]; ++ai) {
        const int32_t x = gatoms[ai];
        if (x < nf_) {  // (a face that lost all its pieces is not tessellated)
          mixed[g] = in_.dropped_faces && (*in_.dropped_faces)[tb_ + x];
          continue;
        }
        const int32_t i = face_of_atom(x);
        const auto& drops = (*in_.dropped_boxes)[(*in_.tess_of)[tb_ + i]];
        if (drops.empty()) continue;
        const Box b = atom_box(x);
        if (drops.size() > kDropsScanned) {
          if (drop_tree[i].empty()) drop_tree[i].build(drops, 0, static_cast<int32_t>(drops.size()));
          mixed[g] = drop_tree[i].any_overlap(drops, b);
          continue;
        }
        for (const Box& d : drops)
          if (d.overlaps(b)) {
            mixed[g] = 1;
            break;
          }
      }
    return mixed;
  }

  // The box of atom x: its face's, or its sub-triangle's (the corners' certified boxes)
  Box atom_box(int32_t x) const {
    if (x < nf_) return soup_.tri_box[tb_ + x];
    const int32_t i = face_of_atom(x);
    const SubTri& st = (*in_.tess)[(*in_.tess_of)[tb_ + i]].tris[x - atom_base_[i]];
    Box b = in_.pts->box_any(st.v[0]);
    b.add(in_.pts->box_any(st.v[1]));
    b.add(in_.pts->box_any(st.v[2]));
    return b;
  }

  // Whether a few atoms of the group `comp` include one in cells killed for P, on a face whose
  // points the grid decides (ClassifyInput::grid_faces): that atom is discarded, and a group
  // has one decision (mixed_groups), so the group is, without a ray.
  static constexpr int kKilledSamples = 8;
  bool killed_group(const std::vector<int32_t>& comp) const {
    if (!in_.killed_cells || !in_.grid_faces) return false;
    for (size_t j = 0; j < comp.size() && j < static_cast<size_t>(kKilledSamples); ++j) {
      const int32_t x = comp[j], f = tb_ + (x < nf_ ? x : face_of_atom(x));
      if ((*in_.grid_faces)[f] && in_.killed_cells->plane_box_killed(soup_, P_, atom_box(x), f, f))
        return true;
    }
    return false;
  }

  // Whether the group `comp` lies on a face of a primitive before P (general path): then
  // decide_labels discards it whatever its labels (of coincident copies only the lowest
  // triangle's is output), so no ray is needed. A group lies on one side of every piece on
  // its faces (the edges of coplanar triangles inside them among them; an edge inside a flat
  // patch only where the triangle across it is coplanar, of the same primitive, so also
  // lower), so one sample strictly inside a lower coplanar triangle (exact orient2d in the
  // face's projection) decides it. A few atoms' centroids are tried (one may lie on the
  // edge between two triangles of a flat patch); else the ray decides. Not for a
  // self-intersecting P (its coincident faces are told apart by triangle).
  static constexpr int kCoverSamples = 4;
  bool covered_by_lower(const std::vector<int32_t>& comp) const {
    const auto* beg = in_.lower_coplanar_begin;
    const auto* lst = in_.lower_coplanar_list;
    if (!beg || (in_.winding && (*in_.winding)[P_])) return false;
    for (size_t j = 0; j < comp.size() && j < static_cast<size_t>(kCoverSamples); ++j) {
      int32_t x = comp[j], f = tb_ + (x < nf_ ? x : face_of_atom(x));
      if ((*beg)[f] == (*beg)[f + 1]) continue;
      LoosePoint o;
      MakeFiner mk;
      origin(x, o, mk);
      const int32_t* fv = soup_.tv(f);
      int k = dominant_axis(soup_.vp(fv[0]), soup_.vp(fv[1]), soup_.vp(fv[2]));
      for (int32_t i = (*beg)[f]; i < (*beg)[f + 1]; ++i) {
        const int32_t* v = soup_.tv((*lst)[i]);
        const double *a = soup_.vp(v[0]), *b = soup_.vp(v[1]), *cc = soup_.vp(v[2]);
        int s = orient2d_axis(k, a, b, cc);
        if (orient2d_loose(k, a, b, o, mk) * s > 0 && orient2d_loose(k, b, cc, o, mk) * s > 0 &&
            orient2d_loose(k, cc, a, o, mk) * s > 0)
          return true;
      }
    }
    return false;
  }

  // The general path's groups extend across a face edge piece p-q (face edge slot s = 3t + k)
  // when no other surface lies along that edge on either side (edge_barrier): moving across
  // it along P's surface, no other primitive is entered, left or touched (a surface meeting
  // the open piece would leave a piece along the edge on both faces, a coplanar surface
  // reaching it one on the face it bends away from), so the labels are the same. The atom
  // across is the sub-triangle with the same edge piece (find_piece; none when the two faces
  // split the edge at different points: then it stays a barrier) or the whole face. Not for a
  // self-intersecting P, whose coincident faces are told apart by their triangles.
  template <class Visit>
  void visit_across(int32_t s, int32_t p, int32_t q, Visit&& visit) const {
    const auto* bar = in_.edge_barrier;
    if (!bar || (*bar)[s] || (in_.winding && (*in_.winding)[P_])) return;
    int32_t a = soup_.adj[s];
    if (a < 0 || (*bar)[a] || (*in_.dead)[a / 3]) return;
    int32_t t2 = a / 3, i2 = t2 - tb_;
    if (atom_base_[i2] < 0) {
      const int32_t* v = soup_.tv(t2);
      int k2 = a % 3;
      if (std::minmax(p, q) == std::minmax(v[k2], v[(k2 + 1) % 3])) visit(i2);
      return;
    }
    int32_t j = (*in_.tess)[(*in_.tess_of)[t2]].find_piece(a % 3, p, q);
    if (j >= 0) visit(atom_base_[i2] + j);
  }

  struct Cand {
    int32_t atom, parent, q, dw;  // dw: the winding number's change (self-intersecting q)
  };

  // Winding numbers (README "Winding numbers"): primitive Q's set is where its winding number
  // is at least t_Q (1, or 0 for an inside-out primitive: the complement of the flipped
  // mesh's set). On either side of the atom Q's winding number is the ray's count, or that
  // count changed by the net orientation of Q's coplanar triangles there (crossing a
  // triangle from its front to its back adds 1). A primitive not ray-tested against itself
  // (no self-intersections) is outside in front of its faces and inside behind them.
  // The labels of a group: per primitive with a ray hit, its winding numbers just in front
  // of and just behind the atom, whether the atom lies on its surface, and the smallest of
  // its coincident live triangles there.
  struct GenLabel {
    int32_t prim, wf, wb, min_tri;
    bool on;
  };
  using GenLabels = std::vector<GenLabel>;  // sorted by primitive
  GenLabels labels_of(const CopQuery& cq) const {
    GenLabels L;
    for (const CopHit& h : cq.hits) {
      int wf = h.wind, wb = h.wind;
      if (cq.q_side > 0) wb += h.net;
      else wf -= h.net;
      L.push_back({h.prim, wf, wb, h.on ? h.min_tri : INT32_MAX, h.on});
    }
    std::sort(L.begin(), L.end(), [](const GenLabel& a, const GenLabel& b) { return a.prim < b.prim; });
    canonical_labels(L);
    return L;
  }
  // On a side of P's surface where P's membership fixes a node of the tree (forced_), the
  // labels of the primitives under it do not change any decision, and the general path drops
  // pieces across which only they change (general.cpp, one_sided_piece): a group may then
  // hold points where they differ. Such a label is given the other side's value (it is the
  // same all over the group), and where it comes after P, not "on" (a coincidence with a
  // later primitive's face discards nothing), so every group's labels are one set wherever
  // they were sampled or carried from. Winding 0 on both sides, not on: no label.
  void canonical_labels(GenLabels& L) const {
    if (!forced_[0] && !forced_[1]) return;
    size_t n = 0;
    for (GenLabel h : L) {
      if (h.prim != P_) {
        for (int b = 0; b < 2; ++b) {
          if (!forced_[b] || !in_.tree->leaves_under_any(h.prim, *forced_[b])) continue;
          if (b == 0) h.wf = h.wb;
          else h.wb = h.wf;
          if (h.prim > P_) {
            h.on = false;
            h.min_tri = INT32_MAX;
          }
        }
        if (h.wf == 0 && h.wb == 0 && !h.on) continue;
      }
      L[n++] = h;
    }
    L.resize(n);
  }
  // Across a piece where only q's surface crosses P's face, transversally: q's winding
  // number changes by dw on both sides of the face, nothing else (a self-intersecting q: dw
  // from the side of its triangle's plane entered). False where q's surface contains the atom.
  static bool step(GenLabels& L, int32_t q, int dw) {
    auto it = find_label(L, q);
    if (it == L.end() || it->prim != q) {
      L.insert(it, {q, dw, dw, INT32_MAX, false});
      return true;
    }
    if (it->on || it->wf != it->wb) return false;
    it->wf = it->wb = it->wf + dw;
    if (it->wf == 0) L.erase(it);
    return true;
  }
  // The same for a clean q: its membership toggles (winding number 0 <-> 1, or 0 <-> -1 when
  // inside-out), so the step is down where q's set holds the atom (w >= t_q), else up.
  bool toggle(GenLabels& L, int32_t q) const {
    const int t = soup_.inside_out[q] ? 0 : 1;
    auto it = find_label(L, q);
    const int w = it == L.end() || it->prim != q ? 0 : it->wf;  // (no label: winding 0)
    return step(L, q, w >= t ? -1 : 1);
  }
  static GenLabels::iterator find_label(GenLabels& L, int32_t q) {
    return std::lower_bound(L.begin(), L.end(), q,
                            [](const GenLabel& a, int32_t p) { return a.prim < p; });
  }
  static bool same_labels(const GenLabels& a, const GenLabels& b) {
    return a.size() == b.size() &&
           std::equal(a.begin(), a.end(), b.begin(), [](const GenLabel& x, const GenLabel& y) {
             return x.prim == y.prim && x.wf == y.wf && x.wb == y.wb && x.on == y.on;
           });
  }
  // Winding numbers (README "Winding numbers"): primitive Q's set is where its winding number
  // is at least t_Q (1, or 0 for an inside-out primitive: the complement of the flipped
  // mesh's set). On either side of the atom Q's winding number is the ray's count, or that
  // count changed by the net orientation of Q's coplanar triangles there (crossing a
  // triangle from its front to its back adds 1). A primitive not ray-tested against itself
  // (no self-intersections) is outside in front of its faces and inside behind them.
  // `face`: the atom's face.
  int8_t decide_labels(const GenLabels& L, int32_t face) const {
    std::vector<int32_t> fr, bh;
    bool self_front = false, self_behind = true;
    int32_t min_tri = face;
    for (const GenLabel& h : L) {
      const bool io = soup_.inside_out[h.prim];
      const int t = io ? 0 : 1;
      const bool mf = h.wf >= t, mb = h.wb >= t;
      if (h.on) min_tri = std::min(min_tri, h.min_tri);
      if (h.prim == P_) {
        self_front = mf;
        self_behind = mb;
        continue;
      }
      if (mf != io) fr.push_back(h.prim);  // (labels differing from far; L is sorted)
      if (mb != io) bh.push_back(h.prim);
    }
    bool front = in_.tree->eval(fr.data(), static_cast<int>(fr.size()), P_, self_front);
    bool behind = in_.tree->eval(bh.data(), static_cast<int>(bh.size()), P_, self_behind);
    if (front == behind) return kDiscard;
    // coincident atoms (coplanar triangles containing the origin, of any primitive) have the
    // same two sides, so the same decision: only the one on the lowest triangle is kept
    if (min_tri < face) return kDiscard;
    return behind ? kKeep : kFlip;
  }
  const Ctx& c_;
  const ClassifyInput& in_;
  const Soup& soup_;
  int32_t P_;
  ClassifyOutput& out_;
  ClassifyStats& st_;
  int32_t tb_ = 0, nf_ = 0, natoms_ = 0;
  const std::vector<int32_t>* forced_[2] = {nullptr, nullptr};  // ClassifyInput::fixed_nodes of P
  std::vector<int32_t> atom_base_, atom_face_, group_of_;
  std::vector<Group> groups_;
  std::vector<int32_t> pool_;
  std::deque<Cand> cands_, deferred_;
  std::unordered_map<uint64_t, bool> undecided_;  // undecided_across, by parent/segment
  std::vector<int32_t> stack_;
  std::vector<int32_t> lab_, flip_;  // scratch (no allocation per group)
  std::vector<std::pair<int32_t, int32_t>> wpool_, wlab_, wflip_;  // winding numbers
  WindQuery wq_;

  int8_t decide(const int32_t* S, int n) const {
    bool front = in_.tree->eval(S, n, P_, false);
    bool behind = in_.tree->eval(S, n, P_, true);
    if (front == behind) return kDiscard;
    return behind ? kKeep : kFlip;
  }

  // With winding numbers W (sorted, nonzero; P's own is the one in front of the atom): a
  // self-intersecting Q is in its set where its winding number is at least t_Q (1, or 0
  // when inside-out), P behind its face has its front value plus one.
  int8_t decide_winding(const int32_t* S, int n, const std::vector<std::pair<int32_t, int32_t>>& W) {
    std::vector<int32_t>& L = dec_scratch_;
    L.assign(S, S + n);
    int wp = 0;
    for (auto [q, w] : W) {
      if (q == P_) {
        wp = w;
        continue;
      }
      const bool io = soup_.inside_out[q];
      if ((w >= (io ? 0 : 1)) != io) L.push_back(q);
    }
    std::sort(L.begin(), L.end());
    const int tp = soup_.inside_out[P_] ? 0 : 1;
    const bool self_front = wp >= tp, self_behind = wp + 1 >= tp;
    if (!(*in_.winding)[P_]) {  // a clean P: outside in front, inside behind
      bool front = in_.tree->eval(L.data(), static_cast<int>(L.size()), P_, false);
      bool behind = in_.tree->eval(L.data(), static_cast<int>(L.size()), P_, true);
      return front == behind ? kDiscard : behind ? kKeep : kFlip;
    }
    if (self_front == self_behind) return kDiscard;  // not on P's boundary
    bool front = in_.tree->eval(L.data(), static_cast<int>(L.size()), P_, self_front);
    bool behind = in_.tree->eval(L.data(), static_cast<int>(L.size()), P_, self_behind);
    if (front == behind) return kDiscard;
    return behind ? kKeep : kFlip;
  }

  // A group with labels S (and W), unknown for the primitives in U; decided by finalize().
  int32_t new_group(const int32_t* S, int n, const std::vector<std::pair<int32_t, int32_t>>* W,
                    const std::vector<int32_t>& U) {
    Group g;
    g.lb = static_cast<int32_t>(pool_.size());
    pool_.insert(pool_.end(), S, S + n);
    g.le = static_cast<int32_t>(pool_.size());
    g.wb = static_cast<int32_t>(wpool_.size());
    if (W) wpool_.insert(wpool_.end(), W->begin(), W->end());
    g.we = static_cast<int32_t>(wpool_.size());
    g.ub = static_cast<int32_t>(upool_.size());
    upool_.insert(upool_.end(), U.begin(), U.end());
    g.ue = static_cast<int32_t>(upool_.size());
    g.dec = kDiscard;
    groups_.push_back(g);
    return static_cast<int32_t>(groups_.size()) - 1;
  }

  int8_t decide_labels(const Group& g) {
    const int32_t* S = pool_.data() + g.lb;
    const int n = g.le - g.lb;
    if (!in_.winding) return decide(S, n);
    wdec_.assign(wpool_.begin() + g.wb, wpool_.begin() + g.we);
    return decide_winding(S, n, wdec_);
  }

  // The decision of group gi once flooded (its atoms in members_, the primitives whose
  // left-out segments cross them in dropped_). Segments are dropped only where the
  // membership does not depend on P (KillGrid), so the part of P's surface where it does
  // is bounded by inserted segments: a group lies wholly in it (live) or wholly outside it.
  // Its labels are exact where it was entered (a ray, or across a segment from a group with
  // exact labels), except for its unknown primitives: with none, the decision there is the
  // group's; with some, when it does not depend on them (three-valued evaluation), else a
  // ray gives exact labels. A live group's labels hold all over it; a discarded one's may
  // be wrong beyond its dropped segments, so those primitives become unknown there.
  void finalize(int32_t gi) {
    Group& g = groups_[gi];
    int8_t d;
    if (g.ub == g.ue) {
      d = decide_labels(g);
    } else {
      d = decide_unknown(g);
      if (d < 0) {
        relabel_by_ray(gi);
        d = decide_labels(groups_[gi]);
      }
    }
    Group& h = groups_[gi];
    h.dec = d;
    if (d == kDiscard && !dropped_.empty()) {
      std::sort(dropped_.begin(), dropped_.end());
      dropped_.erase(std::unique(dropped_.begin(), dropped_.end()), dropped_.end());
      unk_.clear();
      std::set_union(upool_.begin() + h.ub, upool_.begin() + h.ue, dropped_.begin(), dropped_.end(),
                     std::back_inserter(unk_));
      h.ub = static_cast<int32_t>(upool_.size());
      upool_.insert(upool_.end(), unk_.begin(), unk_.end());
      h.ue = static_cast<int32_t>(upool_.size());
    }
  }

  // Three-valued decision with the labels S (and W) where the primitives U (sorted) are of
  // unknown label: -1 when it depends on them.
  int8_t decide_unknown(const int32_t* S, int n, const std::pair<int32_t, int32_t>* W, int nw,
                        const int32_t* ub, int nu) {
    std::vector<int32_t>& L = dec_scratch_;
    L.clear();
    const int32_t* ue = ub + nu;
    auto unknown = [&](int32_t q) { return std::binary_search(ub, ue, q); };
    for (int i = 0; i < n; ++i)
      if (!unknown(S[i])) L.push_back(S[i]);
    bool self_front = false, self_behind = true;
    const bool self_winding = in_.winding && (*in_.winding)[P_];
    if (self_winding) {  // winding number 0 in front unless listed
      const int tp = soup_.inside_out[P_] ? 0 : 1;
      self_front = 0 >= tp;
      self_behind = 1 >= tp;
    }
    for (int i = 0; i < nw; ++i) {
      auto [q, w] = W[i];
      const bool io = soup_.inside_out[q];
      if (q == P_) {  // (P's own segments are never dropped: P is never unknown)
        const int tp = io ? 0 : 1;
        self_front = w >= tp;
        self_behind = w + 1 >= tp;
      } else if (!unknown(q) && (w >= (io ? 0 : 1)) != io) {
        L.push_back(q);
      }
    }
    std::sort(L.begin(), L.end());
    if (self_winding && self_front == self_behind) return kDiscard;
    const int nl = static_cast<int>(L.size());
    int front = in_.tree->eval3(L.data(), nl, ub, nu, P_, self_front);
    int behind = in_.tree->eval3(L.data(), nl, ub, nu, P_, self_behind);
    if (front == 2 || behind == 2) return -1;
    if (front == behind) return kDiscard;
    return behind ? kKeep : kFlip;
  }
  // Whether the atom across candidate cd's segment would be undecided with the labels
  // toggled from its parent's (in lab_, wlab_, unk_); the same for every candidate of one
  // parent, segment primitive and winding change, so remembered.
  bool undecided_across(const Cand& cd) {
    const uint64_t key = (uint64_t(uint32_t(cd.parent)) << 32) | (uint32_t(cd.q) << 2 | uint32_t(cd.dw + 1));
    auto it = undecided_.find(key);
    if (it != undecided_.end()) return it->second;
    bool u = decide_unknown(lab_.data(), static_cast<int>(lab_.size()), wlab_.data(),
                            static_cast<int>(wlab_.size()), unk_.data(), static_cast<int>(unk_.size())) < 0;
    undecided_.emplace(key, u);
    return u;
  }
  int8_t decide_unknown(const Group& g) {
    return decide_unknown(pool_.data() + g.lb, g.le - g.lb, wpool_.data() + g.wb, g.we - g.wb,
                          upool_.data() + g.ub, g.ue - g.ub);
  }

  // Labels at the centroid of atom x by a ray: S (and the winding numbers in wq_.W); false
  // when the centroid lies on another surface.
  bool shoot_from(int32_t x, std::vector<int32_t>& S) {
    LoosePoint o;
    MakeFiner mk;
    origin(x, o, mk);
    WindQuery* wq = nullptr;
    if (in_.winding) {
      wq_.face = tb_ + (x < nf_ ? x : face_of_atom(x));
      wq = &wq_;
    }
    return shoot(c_, P_, o, mk, S, st_, nullptr, wq) != kShootBadOrigin;
  }

  // Pairs of faces that were not tested (KillGrid::pair_needed) leave their segments out of
  // both faces; such a segment on this face lies outside its live box, so an atom reaching
  // outside that box may be crossed by one of any primitive whose box it meets: those
  // primitives join the atom's left-out ones (dropped_).
  void taint_untested(int32_t x) {
    const int32_t face = tb_ + (x < nf_ ? x : face_of_atom(x));
    const Box& L = in_.kills->live(face);
    // (a face whose live box holds its box has all its segments: nothing to do)
    if (L.contains(soup_.tri_box[face])) return;
    const Box b = atom_box(x);
    if (x >= nf_ && L.contains(b)) return;
    const auto& nb_begin = *in_.nb_begin;
    const auto& nb_list = *in_.nb_list;
    for (int32_t i = nb_begin[P_]; i < nb_begin[P_ + 1]; ++i)
      if (soup_.prim_box[nb_list[i]].overlaps(b)) dropped_.push_back(nb_list[i]);
  }

  // Exact labels for group gi by a ray from one of its atoms; its unknowns are cleared.
  void relabel_by_ray(int32_t gi) {
    std::vector<int32_t> S;
    for (size_t h = 0; h < members_.size() && h < 16; ++h) {
      if (!shoot_from(members_[h], S)) continue;
      Group& g = groups_[gi];
      g.lb = static_cast<int32_t>(pool_.size());
      pool_.insert(pool_.end(), S.begin(), S.end());
      g.le = static_cast<int32_t>(pool_.size());
      g.wb = static_cast<int32_t>(wpool_.size());
      if (in_.winding) wpool_.insert(wpool_.end(), wq_.W.begin(), wq_.W.end());
      g.we = static_cast<int32_t>(wpool_.size());
      g.ub = g.ue = static_cast<int32_t>(upool_.size());
      return;
    }
    std::ostringstream s;
    s << soup_.who(P_) << ": could not classify a part of its surface (every sample point lies "
         "on another primitive's surface); not supported yet";
    throw UnsupportedError(s.str());
  }
  std::vector<int32_t> dec_scratch_;
  std::vector<int32_t> upool_, unk_, members_, dropped_;
  std::vector<std::pair<int32_t, int32_t>> wdec_;
  struct Pending {
    int32_t g, h, q, dw;
  };
  std::vector<Pending> pending_;  // consistency checks of the group being flooded

  // The labels across a segment of primitive q (dw == 0: q clean, its label toggles) or of a
  // self-intersecting q (its winding number changes by dw).
  void toggled(int32_t g, int32_t q, int32_t dw, std::vector<int32_t>& out,
               std::vector<std::pair<int32_t, int32_t>>& wout) const {
    const Group& x = groups_[g];
    wout.assign(wpool_.begin() + x.wb, wpool_.begin() + x.we);
    if (dw != 0) {
      out.assign(pool_.begin() + x.lb, pool_.begin() + x.le);
      auto it = std::lower_bound(wout.begin(), wout.end(), std::make_pair(q, INT32_MIN));
      if (it != wout.end() && it->first == q) {
        it->second += dw;
        if (it->second == 0) wout.erase(it);
      } else {
        wout.insert(it, {q, dw});
      }
      return;
    }
    out.clear();
    bool done = false;
    for (int32_t i = x.lb; i < x.le; ++i) {
      int32_t v = pool_[i];
      if (!done && v >= q) {
        done = true;
        if (v == q) continue;  // remove
        out.push_back(q);
      }
      out.push_back(v);
    }
    if (!done) out.push_back(q);
  }

  // The labels across a segment agree with those of the group found there (a certificate
  // that no intersection was missed), on the primitives known in both groups.
  void check_flip(int32_t g, int32_t h, int32_t q, int32_t dw) {
    std::vector<int32_t>& t = flip_;
    toggled(g, q, dw, t, wflip_);
    const Group& x = groups_[g];
    const Group& y = groups_[h];
    bool ok;
    if (x.ub == x.ue && y.ub == y.ue) {
      ok = static_cast<int32_t>(t.size()) == y.le - y.lb &&
           std::equal(t.begin(), t.end(), pool_.begin() + y.lb) &&
           static_cast<int32_t>(wflip_.size()) == y.we - y.wb &&
           std::equal(wflip_.begin(), wflip_.end(), wpool_.begin() + y.wb);
    } else {
      auto known = [&](int32_t p) {
        return !std::binary_search(upool_.begin() + x.ub, upool_.begin() + x.ue, p) &&
               !std::binary_search(upool_.begin() + y.ub, upool_.begin() + y.ue, p);
      };
      auto same_known = [&](auto b1, auto e1, auto b2, auto e2, auto prim) {
        for (;;) {
          while (b1 != e1 && !known(prim(*b1))) ++b1;
          while (b2 != e2 && !known(prim(*b2))) ++b2;
          if (b1 == e1 || b2 == e2) return b1 == e1 && b2 == e2;
          if (!(*b1 == *b2)) return false;
          ++b1;
          ++b2;
        }
      };
      ok = same_known(t.begin(), t.end(), pool_.begin() + y.lb, pool_.begin() + y.le,
                      [](int32_t p) { return p; }) &&
           same_known(wflip_.begin(), wflip_.end(), wpool_.begin() + y.wb, wpool_.begin() + y.we,
                      [](const std::pair<int32_t, int32_t>& p) { return p.first; });
    }
    if (!ok) inconsistent();
  }

  [[noreturn]] void inconsistent() const {
    std::ostringstream s;
    s << soup_.who(P_) << ": inconsistent inside/outside labels across an intersection curve "
         "(a degenerate configuration); not supported yet";
    throw UnsupportedError(s.str());
  }

  // An exact point strictly inside the atom: its centroid (variant 0), or for variants 1-3
  // (the general path's further samples, when the centroid lies on another surface, e.g. on
  // an edge of a coincident face) the centroid of the centroid and two of its corners.
  template <class T>
  static HP<T> sample(const HP<T>& a, const HP<T>& b, const HP<T>& c, int variant) {
    HP<T> m = hp_centroid(a, b, c);
    if (variant == 1) return hp_centroid(m, a, b);
    if (variant == 2) return hp_centroid(m, b, c);
    if (variant == 3) return hp_centroid(m, c, a);
    return m;
  }
  // On a face in an axis-parallel plane x_k = w, the sample's nearest double point with
  // x_k = w lies exactly on the face; when a filter proves it strictly inside the atom's
  // triangle (corners C, in projection k) it is the ray origin, and every predicate of the
  // ray on it is an input-point one (a double filter; the sample's own coordinates, of high
  // degree when its corners are implicit, are never needed). CAD faces mostly lie in such
  // planes. False: the sample itself is used.
  static bool explicit_origin(const HP<Interval>& s, const HP<Interval> C[3], int k, double w,
                              LoosePoint& o) {
    Box b;
    if (!quotient_box(s, b)) return false;
    double p[3];
    for (int j = 0; j < 3; ++j) p[j] = 0.5 * (b.lo[j] + b.hi[j]);
    p[k] = w;
    const HP<Interval> P = hp_input<Interval>(p);
    int side = 0;
    for (int e = 0; e < 3; ++e) {
      const int r = sign_of(orient2d_h_expr(k, C[e], C[(e + 1) % 3], P));
      if (r == kUncertain || r == 0 || (side != 0 && r != side)) return false;
      side = r;
    }
    o.iv = P;
    o.is_explicit = true;
    std::copy(p, p + 3, o.xyz);
    return true;
  }
  // (only the exact coordinates are ever asked of an explicit origin, for its box: its
  // predicates are input-point ones, before any finer stage)
  static void make_explicit_finer(LoosePoint& p, bool exact) {
    if (!exact) return;
    p.ex = hp_input<Exact>(p.xyz);
    p.has_exact = true;
  }
  void origin(int32_t atom, LoosePoint& o, MakeFiner& mk, int variant = 0) const {
    const int32_t face = tb_ + (atom < nf_ ? atom : face_of_atom(atom));
    const int32_t* fv = soup_.tv(face);
    const double* fc[3] = {soup_.vp(fv[0]), soup_.vp(fv[1]), soup_.vp(fv[2])};
    HP<Interval> C[3];  // the atom's corners
    // (the finer samples, made where a test on the ray needs them: in double-double first,
    // which decides most of what the intervals leave open -- rotated CAD scenes, where the
    // exact origin's GMP coordinates were asked for every triangle the ray passes)
    if (atom < nf_) {
      for (int j = 0; j < 3; ++j) C[j] = hp_input<Interval>(fc[j]);
      const double *a = fc[0], *b = fc[1], *cc = fc[2];
      mk = [a, b, cc, variant](LoosePoint& p, bool exact) {
        if (exact) {
          p.ex = sample(hp_input<Exact>(a), hp_input<Exact>(b), hp_input<Exact>(cc), variant);
          p.has_exact = true;
        } else {
          p.dd = sample(hp_input<DdBall>(a), hp_input<DdBall>(b), hp_input<DdBall>(cc), variant);
          p.has_dd = true;
        }
      };
    } else {  // a sub-triangle of its face
      const SubTri& st = (*in_.tess)[(*in_.tess_of)[face]].tris[atom - atom_base_[face - tb_]];
      const PointTable* pts = in_.pts;
      for (int j = 0; j < 3; ++j) C[j] = pts->ival(st.v[j]);
      int32_t p0 = st.v[0], p1 = st.v[1], p2 = st.v[2];
      mk = [pts, p0, p1, p2, variant](LoosePoint& p, bool exact) {
        if (exact) {
          HP<Exact> t0, t1, t2;
          p.ex = sample(pts->exact(p0, t0), pts->exact(p1, t1), pts->exact(p2, t2), variant);
          p.has_exact = true;
          return;
        }
        HP<DdBall> t0, t1, t2;
        const HP<DdBall>*d0 = pts->dd(p0, t0), *d1 = pts->dd(p1, t1), *d2 = pts->dd(p2, t2);
        if (d0 && d1 && d2) {
          p.dd = sample(*d0, *d1, *d2, variant);
          p.has_dd = true;
        }
      };
    }
    o.iv = sample(C[0], C[1], C[2], variant);
    const int k = shared_coordinate(fc, 3);
    if (k >= 0 && explicit_origin(o.iv, C, k, fc[0][k], o)) mk = make_explicit_finer;
  }

  int32_t face_of_atom(int32_t atom) const { return atom_face_[atom - nf_]; }

  template <class F>
  void neighbors(int32_t x, F&& emit) const {
    const auto& tess = *in_.tess;
    const auto& tess_of = *in_.tess_of;
    auto across = [&](int32_t t, int k, int32_t p, int32_t q) {
      int32_t a = soup_.adj[3 * t + k];
      if (a < 0) return;
      int32_t t2 = a / 3, k2 = a % 3, i2 = t2 - tb_;
      if ((*in_.dead)[t2]) return;  // trimmed: labels are not tracked there
      if (atom_base_[i2] < 0) {
        emit(i2, -1, 0);
        return;
      }
      int32_t j = tess[tess_of[t2]].find_piece(k2, p, q);
      if (j < 0) throw InternalError("classify: no matching edge piece across a face edge");
      emit(atom_base_[i2] + j, -1, 0);
    };
    if (x < nf_) {
      int32_t t = tb_ + x;
      const int32_t* v = soup_.tv(t);
      for (int k = 0; k < 3; ++k) across(t, k, v[k], v[(k + 1) % 3]);
      return;
    }
    int32_t i = face_of_atom(x);
    int32_t t = tb_ + i;
    const SubTri& st = tess[tess_of[t]].tris[x - atom_base_[i]];
    for (int e = 0; e < 3; ++e) {
      int32_t tag = st.tag[e];
      if (tag == kTagPlain) emit(atom_base_[i] + st.nb[e], -1, 0);
      else if (tag >= soup_.n_prims) emit_winding(i, st, e, tag - soup_.n_prims, emit);
      else if (tag >= 0) emit(atom_base_[i] + st.nb[e], tag, 0);
      else across(t, boundary_edge_of(tag), st.v[e], st.v[(e + 1) % 3]);
    }
  }

  // Across a segment cut by face gface of a self-intersecting primitive: its winding number
  // drops by one entering the side gface faces (its front), rises by one entering its back;
  // the side of the sub-triangle across is that of its vertex off the segment (exact).
  template <class F>
  void emit_winding(int32_t i, const SubTri& st, int e, int32_t gface, F&& emit) const {
    emit(atom_base_[i] + st.nb[e], soup_.tri_prim[gface], winding_step(i, st, e, gface));
  }
  // The change of gface's primitive's winding number from sub-triangle st of face i to its
  // neighbour across edge e, a segment cut by gface.
  int winding_step(int32_t i, const SubTri& st, int e, int32_t gface) const {
    const auto& ft = (*in_.tess)[(*in_.tess_of)[tb_ + i]];
    const SubTri& y = ft.tris[st.nb[e]];
    int32_t a = st.v[e], b = st.v[(e + 1) % 3], off = -1;
    for (int k = 0; k < 3; ++k)
      if (y.v[k] != a && y.v[k] != b) off = y.v[k];
    int side = side_of_plane(*in_.pts, gface, off);
    if (side == 0) throw InternalError("classify: a sub-triangle's vertex on its segment's plane");
    return side > 0 ? -1 : 1;
  }

  void flood(int32_t start, int32_t g) {
    group_of_[start] = g;
    stack_.clear();
    stack_.push_back(start);
    members_.clear();
    dropped_.clear();
    pending_.clear();
    while (!stack_.empty()) {
      int32_t x = stack_.back();
      stack_.pop_back();
      members_.push_back(x);
      if (x >= nf_) {  // the left-out segments crossing this sub-triangle
        int32_t i = face_of_atom(x), j = x - atom_base_[i];
        const auto& sd = (*in_.tess)[(*in_.tess_of)[tb_ + i]].sub_dropped;
        for (auto it = std::lower_bound(sd.begin(), sd.end(), std::make_pair(j, INT32_MIN));
             it != sd.end() && it->first == j; ++it)
          dropped_.push_back(it->second);
      }
      if (in_.kills && in_.kills->has_live()) taint_untested(x);
      neighbors(x, [&](int32_t y, int32_t q, int32_t dw) {
        if (q < 0) {
          if (group_of_[y] < 0) {
            group_of_[y] = g;
            stack_.push_back(y);
          } else if (group_of_[y] != g) {
            inconsistent();
          }
        } else {
          if (group_of_[y] < 0) cands_.push_back({y, g, q, dw});
          else pending_.push_back({g, group_of_[y], q, dw});
        }
      });
    }
    finalize(g);
    for (const Pending& p : pending_) check_flip(p.g, p.h, p.q, p.dw);
  }
};

}  // namespace

namespace {

Ctx make_ctx(const ClassifyInput& in) {
  const Soup& soup = *in.soup;
  Ctx c{in, Box::empty(), 0, 0};
  for (int p = 0; p < soup.n_prims; ++p) c.world.add(soup.prim_box[p]);
  double diag = 0, amax = 0;
  for (int k = 0; k < 3; ++k) {
    diag += (c.world.hi[k] - c.world.lo[k]) * (c.world.hi[k] - c.world.lo[k]);
    amax = std::max(amax, std::max(std::fabs(c.world.lo[k]), std::fabs(c.world.hi[k])));
  }
  diag = std::sqrt(diag);
  c.reach = 4.0 * diag + 1.0;
  c.slack = 1e-9 * (diag + amax) + 1e-300;
  return c;
}

void run_classify(const ClassifyInput& in, ClassifyOutput& out, ClassifyStats& stats, int threads,
                  bool general) {
  const Soup& soup = *in.soup;
  Ctx c = make_ctx(in);
  out.face_decision.assign(soup.n_tris(), kDiscard);
  out.sub_decision.assign(in.tess->size(), {});
  std::vector<ClassifyStats> local(soup.n_prims);
  parallel_for(soup.n_prims, threads, [&](int64_t p) {
    PrimClassifier pc(c, static_cast<int32_t>(p), out, local[p]);
    if (general) pc.run_general();
    else pc.run();
  });
  for (const auto& l : local) {
    stats.inter_groups += l.inter_groups;
    stats.inactive_prims += l.inactive_prims;
    stats.intra_groups += l.intra_groups;
    stats.rays += l.rays;
    stats.explicit_rays += l.explicit_rays;
    stats.ray_retries += l.ray_retries;
    stats.faces_trimmed_early += l.faces_trimmed_early;
    stats.covered_groups += l.covered_groups;
    stats.killed_groups += l.killed_groups;
    stats.mixed_groups += l.mixed_groups;
    stats.carried_groups += l.carried_groups;
  }
}

}  // namespace

void classify(const ClassifyInput& in, ClassifyOutput& out, ClassifyStats& stats, int threads) {
  run_classify(in, out, stats, threads, false);
}

void classify_general(const ClassifyInput& in, ClassifyOutput& out, ClassifyStats& stats,
                      int threads) {
  run_classify(in, out, stats, threads, true);
}

}  // namespace ncsg
