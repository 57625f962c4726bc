#include "trim.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "parallel.hpp"
#include "predicates.hpp"

namespace ncsg {

namespace {

void ray_dir(int i, double d[3]) {
  double z = 1.0 - 2.0 * std::fmod(0.6180339887498949 * (i + 1) + 0.3141592, 1.0);
  double th = 2.399963229728653 * (i + 1) + 0.5772;
  double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  d[0] = r * std::cos(th);
  d[1] = r * std::sin(th);
  d[2] = z;
}

}  // namespace

// Exact orient3d on input points only; directions through an edge or a vertex of Q, or lying
// in a triangle's plane, are rejected. The winding number is the signed count of crossings
// (leaving a face from behind: +1); for a clean Q, enclosed is its parity.
int ray_enclosed(const Soup& soup, const Bvh& bvh, const double* v, double reach, double slack) {
  for (int attempt = 0; attempt < 64; ++attempt) {
    double d[3], q[3];
    ray_dir(attempt, d);
    for (int k = 0; k < 3; ++k) q[k] = v[k] + reach * d[k];
    int wind = 0, inside_out = 0;
    bool retry = false;
    bvh.query_segment(v, q, slack, [&](int32_t t) {
      if (retry) return;
      inside_out = soup.inside_out[soup.tri_prim[t]];
      const int32_t* c = soup.tv(t);
      const double *a = soup.vp(c[0]), *b = soup.vp(c[1]), *cc = soup.vp(c[2]);
      int sq = orient3d(a, b, cc, q);
      if (sq == 0) {
        retry = true;
        return;
      }
      int so = orient3d(a, b, cc, v);
      if (so == 0 || so == sq) return;  // (v is in the plane but off the triangle)
      int e1 = orient3d(v, q, a, b), e2 = orient3d(v, q, b, cc), e3 = orient3d(v, q, cc, a);
      if ((e1 > 0 && e2 > 0 && e3 > 0) || (e1 < 0 && e2 < 0 && e3 < 0)) {
        wind -= so;
        return;
      }
      bool pos = e1 > 0 || e2 > 0 || e3 > 0, neg = e1 < 0 || e2 < 0 || e3 < 0;
      if (pos && neg) return;
      retry = true;
    });
    // in Q's set where w >= 1 (>= 0 inside-out); enclosed: the label that is not far
    if (!retry) return inside_out ? wind < 0 : wind >= 1;
  }
  throw InternalError("trimming: no ray direction avoids every edge and vertex");
}

void ray_scale(const Soup& soup, double& reach, double& slack) {
  Box world = Box::empty();
  for (int p = 0; p < soup.n_prims; ++p) world.add(soup.prim_box[p]);
  double diag = 0, amax = 0;
  for (int k = 0; k < 3; ++k) {
    diag += (world.hi[k] - world.lo[k]) * (world.hi[k] - world.lo[k]);
    amax = std::max(amax, std::max(std::fabs(world.lo[k]), std::fabs(world.hi[k])));
  }
  diag = std::sqrt(diag);
  reach = 4.0 * diag + 1.0;
  slack = 1e-9 * (diag + amax) + 1e-300;
}

namespace {

struct TrimCtx {
  const Soup& soup;
  const CsgTree& tree;
  const std::vector<Bvh>& bvhs;
  const std::vector<int32_t>& nb_begin;
  const std::vector<int32_t>& nb_list;
  std::vector<int32_t> anc[2];
  double reach = 0, slack = 0;

  TrimCtx(const Soup& s, const CsgTree& t, const std::vector<Bvh>& b, const std::vector<int32_t>& nbb,
          const std::vector<int32_t>& nbl)
      : soup(s), tree(t), bvhs(b), nb_begin(nbb), nb_list(nbl) {
    const int np = soup.n_prims;
    for (int e = 0; e < 2; ++e) {
      anc[e].assign(np, -1);
      for (int q = 0; q < np; ++q) anc[e][q] = tree.forced_ancestor(q, e == 1);
    }
    ray_scale(soup, reach, slack);
  }

  // Marks the dead triangles of P. mark_partners(Q, hasq, round) sets hasq[t - tb] = round for
  // every triangle t of P whose box meets the box of a triangle of Q.
  template <class MarkPartners>
  void mark_dead(int32_t P, std::vector<uint8_t>& dead, TrimStats& st, MarkPartners&& mark_partners) const {
    const int32_t tb = soup.prim_tbegin[P], nf = soup.prim_tbegin[P + 1] - tb;
    if (nb_begin[P] == nb_begin[P + 1]) return;
    std::vector<int32_t> stamp(nf, -1), comp(nf, -1), hasq(nf, -1), cand, stack, members;
    int32_t round = 0;
    for (int32_t i = nb_begin[P]; i < nb_begin[P + 1]; ++i) {
      const int32_t Q = nb_list[i];
      if (Q == P) continue;
      int kill = -1;  // the label w.r.t. Q that makes P irrelevant
      for (int e = 0; e < 2; ++e)
        if (anc[e][Q] >= 0 && tree.leaves_under(P, anc[e][Q])) kill = e;
      if (kill < 0) continue;
      ++st.killer_pairs;
      const Box& qb = soup.prim_box[Q];
      cand.clear();
      bvhs[P].query_box(qb, [&](int32_t t) {
        if (soup.tri_box[t].overlaps(qb)) cand.push_back(t);
      });
      ++round;
      for (int32_t t : cand) stamp[t - tb] = round;  // in Q's box
      if (kill == 0) {
        // triangles outside Q's box are outside Q: dead
        for (int32_t j = 0; j < nf; ++j)
          if (stamp[j] != round) dead[tb + j] = 1;
      }
      mark_partners(Q, cand, hasq, round);
      // components of in-box triangles without a Q partner
      for (int32_t t0 : cand) {
        int32_t j0 = t0 - tb;
        if (comp[j0] == round || hasq[j0] == round) continue;
        comp[j0] = round;
        stack.assign(1, t0);
        members.clear();
        int label = -1;
        while (!stack.empty()) {
          int32_t t = stack.back();
          stack.pop_back();
          members.push_back(t);
          for (int k = 0; k < 3; ++k) {
            int32_t a = soup.adj[3 * t + k];
            if (a < 0) continue;
            int32_t u = a / 3, ju = u - tb;
            if (stamp[ju] != round) {
              label = 0;  // a neighbour outside Q's box: outside Q
              continue;
            }
            if (comp[ju] == round || hasq[ju] == round) continue;
            comp[ju] = round;
            stack.push_back(u);
          }
        }
        if (label < 0) {
          bool all_dead = true;  // nothing to learn
          for (int32_t t : members) all_dead = all_dead && dead[t];
          if (all_dead) continue;
          ++st.label_rays;
          label = ray_enclosed(soup, bvhs[Q], soup.vp(soup.tv(members[0])[0]), reach, slack);
        }
        if (label == kill)
          for (int32_t t : members) dead[t] = 1;
      }
    }
  }
};

void sum_stats(const std::vector<TrimStats>& local, const std::vector<uint8_t>& dead, TrimStats& stats) {
  for (auto& l : local) {
    stats.label_rays += l.label_rays;
    stats.killer_pairs += l.killer_pairs;
  }
  for (uint8_t d : dead) stats.dead_triangles += d;
}

// Per-triangle trimming for the octree path: a triangle's partners are those of its pairs.
void mark_dead_by_partners(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
                           const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list,
                           const std::vector<std::pair<int32_t, int32_t>>& pairs,
                           std::vector<uint8_t>& dead, std::vector<TrimStats>& local,
                           int threads) {
  const int np = soup.n_prims;
  const int32_t nt = soup.n_tris();
  TrimCtx ctx(soup, tree, bvhs, nb_begin, nb_list);
  // partner primitives of every triangle (CSR, sorted, unique)
  std::vector<int32_t> pbeg(nt + 1, 0);
  for (auto& pr : pairs) {
    ++pbeg[pr.first + 1];
    ++pbeg[pr.second + 1];
  }
  for (int32_t t = 0; t < nt; ++t) pbeg[t + 1] += pbeg[t];
  std::vector<int32_t> plist(pbeg[nt]);
  {
    std::vector<int32_t> fill(pbeg.begin(), pbeg.end() - 1);
    for (auto& pr : pairs) {
      plist[fill[pr.first]++] = soup.tri_prim[pr.second];
      plist[fill[pr.second]++] = soup.tri_prim[pr.first];
    }
  }
  std::vector<int32_t> pend(nt);
  parallel_for(nt, threads, [&](int64_t t) {
    auto b = plist.begin() + pbeg[t], e = plist.begin() + pbeg[t + 1];
    std::sort(b, e);
    pend[t] = static_cast<int32_t>(std::unique(b, e) - plist.begin());
  }, 256);
  local.assign(np, TrimStats());
  parallel_for(np, threads, [&](int64_t pp) {
    const int32_t P = static_cast<int32_t>(pp), tb = soup.prim_tbegin[P];
    ctx.mark_dead(P, dead, local[P], [&](int32_t Q, const std::vector<int32_t>& cand,
                                         std::vector<int32_t>& hasq, int32_t round) {
      for (int32_t t : cand)
        if (std::binary_search(plist.begin() + pbeg[t], plist.begin() + pend[t], Q)) hasq[t - tb] = round;
    });
  });
}

// The triangles that cannot bound the result, for both paths: those outside their
// primitives' relevance boxes (relevance.hpp); then those whose every grid cell is killed
// (finer; cell_trim.hpp), or, where no grid fits, per_triangle()'s. With kills, the live
// boxes are set before the grid narrows them (KillGrid::init_live) and emptied for the dead
// triangles after.
template <class PerTriangle>
void mark_dead(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
               std::vector<uint8_t>& dead, TrimStats& stats, int threads, bool cell_trimming,
               KillGrid* kills, PerTriangle&& per_triangle) {
  std::vector<Box> rel = relevance_boxes(soup, tree);
  stats.relevance_dead = mark_dead_outside_relevance(soup, rel, dead);
  if (kills) {
    kills->set_relevance(rel);
    kills->init_live(soup, dead);
  }
  if (!(cell_trimming && cell_trim(soup, tree, bvhs, dead, stats.cell, threads, kills, &rel)))
    per_triangle();
  if (kills) kills->finish_live(dead);
}

// Sort pairs whose first items lie in [lo, hi): a counting sort on the first (a
// comparison sort of scenes' hundreds of thousands of pairs cost a tenth of their time),
// then each first item's few seconds.
void sort_by_first(std::vector<std::pair<int32_t, int32_t>>& v, int32_t lo, int32_t hi) {
  if (v.size() < 64) {
    std::sort(v.begin(), v.end());
    return;
  }
  std::vector<int32_t> at(static_cast<size_t>(hi - lo) + 1, 0);
  for (const auto& p : v) ++at[p.first - lo + 1];
  for (size_t i = 1; i < at.size(); ++i) at[i] += at[i - 1];
  std::vector<std::pair<int32_t, int32_t>> out(v.size());
  std::vector<int32_t> fill(at.begin(), at.end() - 1);
  for (const auto& p : v) out[fill[p.first - lo]++] = p;
  for (size_t i = 0; i + 1 < at.size(); ++i)
    if (at[i + 1] - at[i] > 1) std::sort(out.begin() + at[i], out.begin() + at[i + 1]);
  v.swap(out);
}

// Whether the pairs of overlapping triangle boxes of different primitives are few: at most
// kGridPairsPerTriangle per triangle (counted up to that many). The grid of cell_trim costs
// about its cells and each triangle's cells, several per triangle; what it saves is work on
// pairs (tests, pieces, tessellation). With fewer pairs than that, the per-triangle trimming
// decides alone (CAD parts that meet in a few places; objects apart).
constexpr double kGridPairsPerTriangle = 0.25;

bool few_box_pairs(const Soup& soup, const std::vector<Bvh>& bvhs,
                   const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list) {
  const int64_t limit = static_cast<int64_t>(kGridPairsPerTriangle * soup.n_tris());
  int64_t n = 0;
  for (int32_t P = 0; P < soup.n_prims && n <= limit; ++P)
    for (int32_t i = nb_begin[P]; i < nb_begin[P + 1] && n <= limit; ++i) {
      const int32_t Q = nb_list[i];
      if (Q <= P) continue;
      const Bvh &A = bvhs[P], &B = bvhs[Q];
      A.dual_walk(
          B, [&](int32_t a, int32_t b) { return n <= limit && A.node(a).box.overlaps(B.node(b).box); },
          [&](int32_t x, int32_t y) { n += soup.tri_box[x].overlaps(soup.tri_box[y]); });
    }
  return n <= limit;
}

}  // namespace

void trim_candidate_pairs(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
                          const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list,
                          std::vector<std::pair<int32_t, int32_t>>& pairs,
                          std::vector<uint8_t>& dead, TrimStats& stats, int threads,
                          bool cell_trimming, KillGrid* kills) {
  dead.assign(soup.n_tris(), 0);
  if (pairs.empty()) return;
  std::vector<TrimStats> local;
  // (few pairs, kGridPairsPerTriangle: no grid)
  cell_trimming = cell_trimming &&
                  static_cast<double>(pairs.size()) > kGridPairsPerTriangle * soup.n_tris();
  mark_dead(soup, tree, bvhs, dead, stats, threads, cell_trimming, kills, [&] {
    mark_dead_by_partners(soup, tree, bvhs, nb_begin, nb_list, pairs, dead, local, threads);
  });
  sum_stats(local, dead, stats);
  size_t w = 0;
  for (size_t r = 0; r < pairs.size(); ++r)
    if (kills ? kills->pair_needed(soup, pairs[r].first, pairs[r].second)
              : !(dead[pairs[r].first] && dead[pairs[r].second]))
      pairs[w++] = pairs[r];
  stats.trimmed_pairs = static_cast<int64_t>(pairs.size() - w);
  pairs.resize(w);
}

std::vector<std::pair<int32_t, int32_t>> trimmed_box_pairs(
    const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
    const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list,
    std::vector<uint8_t>& dead, TrimStats& stats, int64_t& box_pairs, bool trim, int threads,
    double& trim_seconds, bool cell_trimming, KillGrid* kills, bool dead_known) {
  const int np = soup.n_prims;
  auto t0 = std::chrono::steady_clock::now();
  if (!dead_known) dead.assign(soup.n_tris(), 0);
  std::vector<TrimStats> local(np);
  if (trim && !dead_known && cell_trimming && few_box_pairs(soup, bvhs, nb_begin, nb_list))
    cell_trimming = false;
  if (trim && !dead_known)
    mark_dead(soup, tree, bvhs, dead, stats, threads, cell_trimming, kills, [&] {
      TrimCtx ctx(soup, tree, bvhs, nb_begin, nb_list);
      parallel_for(np, threads, [&](int64_t pp) {
        const int32_t P = static_cast<int32_t>(pp), tb = soup.prim_tbegin[P];
        ctx.mark_dead(P, dead, local[P], [&](int32_t Q, const std::vector<int32_t>& cand,
                                             std::vector<int32_t>& hasq, int32_t round) {
          // an already dead triangle is treated as blocked (smaller components: still exact)
          for (int32_t t : cand)
            if (dead[t] || bvhs[Q].any_overlap(soup.tri_box, soup.tri_box[t])) hasq[t - tb] = round;
        });
      });
    });
  if (!dead_known) sum_stats(local, dead, stats);
  const KillGrid* lv = kills && trim ? kills : nullptr;
  trim_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // the pairs (t < u) of overlapping boxes of triangles of different primitives, except those
  // of two dead triangles; per primitive P those with u in a later primitive, sorted
  std::vector<std::vector<std::pair<int32_t, int32_t>>> per(np);
  std::vector<int64_t> all(np, 0);
  // Trimmed, a pair (x, y) is listed where x's "own" box meets y's box or y's meets x's: the
  // own box is the live box (with kills; pair_needed then decides), else the triangle's box
  // if it is not dead. Per tree node, the union of its items' own boxes bounds them, so a
  // dual traversal drops node pairs of which neither side's own boxes meet the other's.
  const auto& tbox = soup.tri_box;
  std::vector<Box> own;
  std::vector<std::vector<Box>> node_own(trim ? np : 0);
  if (trim) {
    own.resize(tbox.size());
    for (size_t t = 0; t < own.size(); ++t)
      own[t] = lv ? lv->live(static_cast<int32_t>(t)) : (dead[t] ? Box::empty() : tbox[t]);
    parallel_for(np, threads, [&](int64_t pp) { bvhs[pp].node_unions(own, node_own[pp]); });
  }
  parallel_for(np, threads, [&](int64_t pp) {
    const int32_t P = static_cast<int32_t>(pp);
    auto& out = per[P];
    for (int32_t i = nb_begin[P]; i < nb_begin[P + 1]; ++i) {
      const int32_t Q = nb_list[i];
      if (Q <= P) continue;
      if (!trim) {
        bvhs[P].cross_pairs(bvhs[Q], soup.tri_box, [&](int32_t x, int32_t y) { out.push_back({x, y}); });
        continue;
      }
      const Bvh &A = bvhs[P], &B = bvhs[Q];
      const std::vector<Box>&oa = node_own[P], &ob = node_own[Q];
      A.dual_walk(
          B,
          [&](int32_t a, int32_t b) {
            return oa[a].overlaps(B.node(b).box) || ob[b].overlaps(A.node(a).box);
          },
          [&](int32_t x, int32_t y) {
            if ((own[x].overlaps(tbox[y]) || own[y].overlaps(tbox[x])) &&
                (!lv || lv->pair_needed(soup, x, y)))
              out.push_back({x, y});
          });
    }
    sort_by_first(out, soup.prim_tbegin[P], soup.prim_tbegin[P + 1]);
    all[P] = static_cast<int64_t>(out.size());
  });
  size_t total = 0;
  box_pairs = 0;
  for (int p = 0; p < np; ++p) {
    total += per[p].size();
    box_pairs += all[p];
  }
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(total);
  for (auto& v : per) {
    pairs.insert(pairs.end(), v.begin(), v.end());
    std::vector<std::pair<int32_t, int32_t>>().swap(v);
  }
  stats.trimmed_pairs = 0;  // (not enumerated: box_pairs counts the listed pairs only)
  return pairs;
}

namespace {

// Which boxes lie in the closed half-space behind the plane of triangle t (its back: the
// normal points to the front): an axis-parallel t (a CAD face) compares one coordinate with
// its plane's (the sign of orient3d there, orient3d_three), any other asks orient3d of the
// box's eight corners.
class BehindTest {
 public:
  BehindTest(const Soup& soup, int32_t t) {
    const int32_t* v = soup.tv(t);
    for (int i = 0; i < 3; ++i) c_[i] = soup.vp(v[i]);
    k_ = shared_coordinate(c_, 3);
    if (k_ >= 0) front_up_ = orient2d_axis(k_, c_[0], c_[1], c_[2]) > 0;
  }
  bool behind(const Box& b) const {
    if (k_ >= 0) return front_up_ ? b.hi[k_] <= c_[0][k_] : b.lo[k_] >= c_[0][k_];
    for (int i = 0; i < 8; ++i) {
      const double x[3] = {i & 1 ? b.hi[0] : b.lo[0], i & 2 ? b.hi[1] : b.lo[1], i & 4 ? b.hi[2] : b.lo[2]};
      if (orient3d(c_[0], c_[1], c_[2], x) > 0) return false;
    }
    return true;
  }

 private:
  const double* c_[3];
  int k_;               // the shared coordinate of an axis-parallel t, else -1
  bool front_up_ = false;  // (axis-parallel t) its front is where coordinate k_ is larger
};

}  // namespace

int64_t mark_exposed_faces(const Soup& soup, const CsgTree& tree, const std::vector<int32_t>& nb_begin,
                           const std::vector<int32_t>& nb_list, const std::vector<uint8_t>* winding,
                           std::vector<uint8_t>& dead, int threads) {
  const int32_t root = tree.size() - 1;
  std::vector<int32_t> prims;
  for (int32_t P = 0; P < soup.n_prims; ++P) {
    if (!tree.uses(P) || soup.inside_out[P] || (winding && (*winding)[P])) continue;
    const std::vector<int32_t> fixed = tree.fixed_nodes(P, true);
    if (std::find(fixed.begin(), fixed.end(), root) == fixed.end()) continue;
    if (tree.eval(nullptr, 0, P, true) != tree.eval(nullptr, 0, P, false)) continue;
    prims.push_back(P);
  }
  std::vector<int64_t> marked(prims.size(), 0);
  parallel_for(static_cast<int64_t>(prims.size()), threads, [&](int64_t i) {
    const int32_t P = prims[i];
    for (int32_t t = soup.prim_tbegin[P]; t < soup.prim_tbegin[P + 1]; ++t) {
      if (dead[t]) continue;
      const Box& tb = soup.tri_box[t];
      const BehindTest back(soup, t);
      bool exposed = true;
      for (int32_t j = nb_begin[P]; j < nb_begin[P + 1] && exposed; ++j) {
        const int32_t Q = nb_list[j];
        if (Q != P && soup.prim_box[Q].overlaps(tb)) exposed = back.behind(soup.prim_box[Q]);
      }
      if (exposed) {
        dead[t] = 1;
        ++marked[i];
      }
    }
  }, 1);
  int64_t n = 0;
  for (int64_t x : marked) n += x;
  return n;
}

}  // namespace ncsg
