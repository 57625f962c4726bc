#include "convex_kill.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include "parallel.hpp"
#include "predicates.hpp"

namespace ncsg {

ConvexKillers::ConvexKillers(const Soup& soup, const CsgTree& tree,
                             const std::vector<std::vector<int32_t>>& forced,
                             const std::vector<uint8_t>* winding, int threads)
    : soup_(soup), tree_(tree), forced_(forced) {
  const int32_t np = soup.n_prims;
  faces_.assign(np, {});
  box_.assign(np, Box::empty());
  fixes_root_.assign(np, 0);
  verified_ = std::make_unique<std::once_flag[]>(static_cast<size_t>(np));
  built_ = std::make_unique<std::once_flag[]>(static_cast<size_t>(np));
  ready_ = std::make_unique<std::atomic<uint8_t>[]>(static_cast<size_t>(np));
  for (int32_t R = 0; R < np; ++R) ready_[R].store(0, std::memory_order_relaxed);
  last_beyond_ = std::make_unique<std::atomic<int32_t>[]>(static_cast<size_t>(np));
  for (int32_t R = 0; R < np; ++R) last_beyond_[R].store(0, std::memory_order_relaxed);
  convex_ = std::make_unique<std::atomic<int8_t>[]>(static_cast<size_t>(np));
  for (int32_t R = 0; R < np; ++R) convex_[R].store(-1, std::memory_order_relaxed);
  const int32_t root = tree.size() - 1;  // (postfix: the last node)
  for (int32_t R = 0; R < np; ++R) {
    const int32_t nt = soup.prim_tbegin[R + 1] - soup.prim_tbegin[R];
    if ((winding && (*winding)[R]) || soup.inside_out[R] || nt < 4 || nt > kMaxTriangles) continue;
    if (forced[2 * static_cast<size_t>(R)].empty() && forced[2 * static_cast<size_t>(R) + 1].empty()) continue;
    // (grown: the certified boxes of ends on R's faces reach a few ulps past R's box; the box
    // is a filter only)
    Box bx = soup.prim_box[R];
    for (int k = 0; k < 3; ++k) {
      const double m = 1e-9 * std::max({1.0, std::fabs(bx.lo[k]), std::fabs(bx.hi[k])});
      bx.lo[k] -= m;
      bx.hi[k] += m;
    }
    box_[R] = bx;
    ++n_candidates_;
    any_outside_ = any_outside_ || !forced[2 * static_cast<size_t>(R)].empty();
    for (int b = 0; b < 2; ++b)
      for (int32_t x : forced[2 * static_cast<size_t>(R) + b])
        if (x == root) fixes_root_[R] |= 1 << b;
  }
  if (n_candidates_ > 0) bvh_.build(box_, 0, np, threads);
}

// R's faces if every edge of R is convex and R is one component, else none; made on first use
// (most candidates never are)
const std::vector<ConvexKillers::Face>& ConvexKillers::faces_of(int32_t R) const {
  if (!ready_[R].load(std::memory_order_acquire))
    std::call_once(built_[R], [&] {
      build_faces(R);
      ready_[R].store(1, std::memory_order_release);
    });
  return faces_[R];
}

void ConvexKillers::build_faces(int32_t R) const {
  const Soup& soup = soup_;
  const int32_t t0 = soup.prim_tbegin[R], t1 = soup.prim_tbegin[R + 1];
  // every edge convex (the triangle across it on or behind the plane: a quick "no"), and one
  // component (two convex parts side by side would pass the planes' test one by one)
  std::vector<uint8_t> seen(t1 - t0, 0);
  std::vector<int32_t> stack{t0};
  seen[0] = 1;
  int32_t reached = 1;
  while (!stack.empty()) {
    const int32_t t = stack.back();
    stack.pop_back();
    const int32_t* v = soup.tv(t);
    for (int j = 0; j < 3; ++j) {
      const int32_t a = soup.adj[3 * t + j];
      if (a < 0 || soup.fan_next[3 * t + j] != a) return;  // (open or non-manifold edge)
      const int32_t u = a / 3;
      if (u < t0 || u >= t1) return;
      const int32_t w = soup.T[3 * u + (a % 3 + 2) % 3];  // (u's corner off the edge)
      if (orient3d(soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]), soup.vp(w)) > 0) return;
      if (!seen[u - t0]) {
        seen[u - t0] = 1;
        ++reached;
        stack.push_back(u);
      }
    }
  }
  if (reached != t1 - t0) return;
  std::vector<Face> fs;
  for (int32_t t = t0; t < t1; ++t) {
    const int32_t* v = soup.tv(t);
    Face f{soup.vp(v[0]), soup.vp(v[1]), soup.vp(v[2]), {0, 0, 0}, {0, 0, 0}, 0};
    for (int k = 0; k < 3; ++k) f.sign[k] = static_cast<int8_t>(orient2d_axis(k, f.a, f.b, f.c));
    const double e1[3] = {f.b[0] - f.a[0], f.b[1] - f.a[1], f.b[2] - f.a[2]};
    const double e2[3] = {f.c[0] - f.a[0], f.c[1] - f.a[1], f.c[2] - f.a[2]};
    f.n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    f.n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    f.n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    f.d = f.n[0] * f.a[0] + f.n[1] * f.a[1] + f.n[2] * f.a[2];
    fs.push_back(f);
  }
  faces_[R] = std::move(fs);
}

// R (with faces) is convex: every vertex on or behind every face's plane (exact; asked only
// before an exact test would drop a piece)
bool ConvexKillers::convex(int32_t R) const {
  if (convex_[R].load(std::memory_order_acquire) >= 0) return convex_[R].load(std::memory_order_relaxed) == 1;
  std::call_once(verified_[R], [&] {
    const std::vector<Face>& fs = faces_of(R);
    for (const Face& f : fs)
      for (int32_t w = soup_.prim_vbegin[R]; w < soup_.prim_vbegin[R + 1]; ++w)
        if (orient3d(f.a, f.b, f.c, soup_.vp(w)) > 0) {  // (a vertex in front)
          convex_[R].store(0, std::memory_order_release);
          return;
        }
    convex_[R].store(fs.empty() ? 0 : 1, std::memory_order_release);
  });
  return convex_[R].load(std::memory_order_acquire) == 1;
}

int ConvexKillers::kills(int32_t R, int32_t P) const {
  // (membership b fixing the root: the tree depends on no primitive there)
  int m = (fixes_root_[R] >> 1 & 1) | (fixes_root_[R] & 1) << 1;
  if (m == 3) return m;
  if (tree_.leaves_under_any(P, forced_[2 * static_cast<size_t>(R) + 1])) m |= 1;
  if (tree_.leaves_under_any(P, forced_[2 * static_cast<size_t>(R)])) m |= 2;
  return m;
}

int ConvexKillers::end_side(const Face& f, const GEnd& e, const Box& eb, int dir) const {
  // (the end's box, by its corner nearest to the plane, first: most ends are well inside;
  // where that does not tell, an end on an edge whose vertices are both on the side asked, or
  // one on the plane, is there or on the plane)
  double c[3];
  for (int k = 0; k < 3; ++k) c[k] = f.sign[k] * dir < 0 ? eb.hi[k] : eb.lo[k];
  if (in_filter_range(c) && orient3d(f.a, f.b, f.c, c) * dir > 0) return 2;
  const int sa = orient3d(f.a, f.b, f.c, soup_.vp(e.a)) * dir;
  if (e.kind == 0) return sa > 0 ? 2 : (sa == 0 ? 1 : 0);
  const int sb = orient3d(f.a, f.b, f.c, soup_.vp(e.b)) * dir;
  if (sa > 0 && sb > 0) return 2;
  return sa >= 0 && sb >= 0 ? 1 : 0;
}

bool ConvexKillers::roughly_inside(int32_t R, const double m[3]) const {
  // (the face that last told a middle outside first: neighbouring pieces are told by the same
  // face; a race on it changes only the order of the faces tried, not the answer)
  const std::vector<Face>& fs = faces_[R];
  auto beyond = [&](const Face& f) { return f.n[0] * m[0] + f.n[1] * m[1] + f.n[2] * m[2] >= f.d; };
  const int32_t last = last_beyond_[R].load(std::memory_order_relaxed);
  if (beyond(fs[last])) return false;
  for (size_t i = 0; i < fs.size(); ++i)
    if (beyond(fs[i])) {
      last_beyond_[R].store(static_cast<int32_t>(i), std::memory_order_relaxed);
      return false;
    }
  return true;
}

bool ConvexKillers::inside(int32_t R, const GEnd& p, const Box& bp, const GEnd& q, const Box& bq) const {
  for (const Face& f : faces_[R]) {
    const int sp = end_side(f, p, bp, -1);
    if (sp == 0) return false;
    const int sq = end_side(f, q, bq, -1);
    if (sq == 0 || (sp == 1 && sq == 1)) return false;
  }
  return true;
}

bool ConvexKillers::outside(int32_t R, const GEnd& p, const Box& bp, const GEnd& q, const Box& bq,
                            const double mid[3]) const {
  for (const Face& f : faces_[R]) {
    // (a face with both ends strictly in front has the middle in front: the others are skipped
    // by its rough side, a filter)
    if (f.n[0] * mid[0] + f.n[1] * mid[1] + f.n[2] * mid[2] <= f.d) continue;
    const int sp = end_side(f, p, bp, 1);
    if (sp == 0) continue;
    const int sq = end_side(f, q, bq, 1);
    if (sq != 0 && (sp == 2 || sq == 2)) return true;
  }
  return false;
}

bool ConvexKillers::killed(int32_t P, int32_t Q, const GSeg& x, Box& box, Block& block) const {
  if (n_candidates_ == 0 || (block.asks >= Block::kTrialAsks && block.dropped * Block::kAskRate < block.asks))
    return false;
  ++block.asks;
  // (a pair's two pieces, on its two faces, are one segment: the last one dropped is asked again
  // only of which nodes its primitive fixes there)
  if (block.last_r >= 0 && block.last_p == x.p && block.last_q == x.q) {
    const int32_t R = block.last_r;
    if (R != P && R != Q && (kills(R, P) & (block.last_inside ? 1 : 2))) {
      box = block.last_box;
      ++block.dropped;
      return true;
    }
  }
  double mid[3];
  approx_middle(soup_, x, mid);
  // (the ends' certified boxes, made only for a primitive the middle's rough test lets by)
  Box bp, bq;
  bool boxed = false, in = false;
  auto test = [&](int32_t R) {
    if (R == P || R == Q || !candidate(R)) return false;
    const int m = kills(R, P);
    if (!m || faces_of(R).empty()) return false;
    in = roughly_inside(R, mid);
    if (!((m & 1) && in) && !((m & 2) && !in)) return false;
    if (!boxed) {
      bp = block.ends.get(soup_, x.p);
      bq = block.ends.get(soup_, x.q);
      box = bp;
      box.add(bq);
      boxed = true;
    }
    return (in ? box_[R].contains(box) && inside(R, x.p, bp, x.q, bq) : outside(R, x.p, bp, x.q, bq, mid)) &&
           convex(R);
  };
  auto remember = [&](int32_t R, int from) {  // (most recently deciding first)
    for (int i = from; i > 0; --i) block.r[i] = block.r[i - 1];
    block.r[0] = R;
    block.last_r = R;
    block.last_p = x.p;
    block.last_q = x.q;
    block.last_box = box;
    block.last_inside = in;
    ++block.dropped;
    return true;
  };
  for (int i = 0; i < Block::kSize && block.r[i] >= 0; ++i)
    if (test(block.r[i])) return remember(block.r[i], i);
  // (a search over every primitive around the piece: not where few of this block's have found one)
  if (block.searches >= Block::kTrialSearches && block.found * Block::kSearchRate < block.searches)
    return false;
  ++block.searches;
  auto tried = [&](int32_t R) {
    for (int32_t h : block.r)
      if (h == R) return true;
    return false;
  };
  int32_t found = -1;
  auto leaf = [&](int32_t R) {
    if (tried(R) || !test(R)) return false;
    found = R;
    return true;
  };
  // (inside: R's box holds the piece, so its middle; outside: R's box meets the piece, the
  // rest is the relevance boxes' and the trimming's)
  Box at_mid;
  for (int k = 0; k < 3; ++k) at_mid.lo[k] = at_mid.hi[k] = mid[k];
  if (!bvh_.walk([&](const Box& nb) { return nb.contains(at_mid); }, leaf) && any_outside_) {
    Box rough = at_mid;  // (the ends' edges' boxes hold the piece)
    for (const GEnd* e : {&x.p, &x.q}) {
      rough.add(soup_.vp(e->a));
      if (e->kind != 0) rough.add(soup_.vp(e->b));
    }
    // (those whose box holds the middle were asked above)
    bvh_.walk([&](const Box& nb) { return nb.overlaps(rough); },
              [&](int32_t R) { return !box_[R].contains(at_mid) && leaf(R); });
  }
  if (found < 0) return false;
  ++block.found;
  return remember(found, Block::kSize - 1);
}

}  // namespace ncsg
