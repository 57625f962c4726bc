#include "octree.hpp"

#include <algorithm>
#include <numeric>

#include "parallel.hpp"

namespace ncsg {

namespace {

constexpr int kLeafSize = 16;
constexpr int kMaxDepth = 12;

struct Cell {
  Box box;
  int depth;
  std::vector<int32_t> tris;
};

bool multi_prim(const Soup& s, const std::vector<int32_t>& tris) {
  for (size_t i = 1; i < tris.size(); ++i)
    if (s.tri_prim[tris[i]] != s.tri_prim[tris[0]]) return true;
  return false;
}

}  // namespace

void primitive_overlaps(const Soup& soup, std::vector<int32_t>& begin, std::vector<int32_t>& list,
                        std::vector<uint8_t>& prim_active) {
  int np = soup.n_prims;
  prim_active.assign(np, 0);
  std::vector<int32_t> order(np);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    return soup.prim_box[a].lo[0] != soup.prim_box[b].lo[0]
               ? soup.prim_box[a].lo[0] < soup.prim_box[b].lo[0]
               : a < b;
  });
  std::vector<std::pair<int32_t, int32_t>> pp;
  for (int i = 0; i < np; ++i) {
    const Box& a = soup.prim_box[order[i]];
    for (int j = i + 1; j < np && soup.prim_box[order[j]].lo[0] <= a.hi[0]; ++j)
      if (a.overlaps(soup.prim_box[order[j]])) {
        pp.push_back({order[i], order[j]});
        pp.push_back({order[j], order[i]});
      }
  }
  std::sort(pp.begin(), pp.end());
  begin.assign(np + 1, 0);
  list.clear();
  for (auto& e : pp) {
    ++begin[e.first + 1];
    list.push_back(e.second);
    prim_active[e.first] = 1;
  }
  for (int i = 0; i < np; ++i) begin[i + 1] += begin[i];
}

std::vector<std::pair<int32_t, int32_t>> octree_candidate_pairs(const Soup& soup,
                                                                const std::vector<uint8_t>& prim_active,
                                                                OctreeStats& stats, int threads) {
  int np = soup.n_prims;
  std::vector<std::pair<int32_t, int32_t>> pairs;
  Cell root;
  root.depth = 0;
  root.box = Box::empty();
  for (int p = 0; p < np; ++p) {
    if (!prim_active[p]) continue;
    ++stats.active_prims;
    for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t) root.tris.push_back(t);
    root.box.add(soup.prim_box[p]);
  }
  if (root.tris.empty()) return pairs;
  // make it a cube
  double ext = 0;
  for (int k = 0; k < 3; ++k) ext = std::max(ext, root.box.hi[k] - root.box.lo[k]);
  for (int k = 0; k < 3; ++k) root.box.hi[k] = root.box.lo[k] + ext;

  std::vector<Cell> level;
  level.push_back(std::move(root));
  std::vector<std::vector<int32_t>> critical;
  stats.cells = 1;
  while (!level.empty()) {
    std::vector<std::vector<Cell>> kids(level.size());
    std::vector<int8_t> is_critical_leaf(level.size(), 0);
    parallel_for(static_cast<int64_t>(level.size()), threads, [&](int64_t ci) {
      Cell& c = level[ci];
      if (!multi_prim(soup, c.tris)) return;  // non-critical: no pairs here
      bool split = static_cast<int>(c.tris.size()) > kLeafSize && c.depth < kMaxDepth;
      if (split) {
        double mid[3];
        for (int k = 0; k < 3; ++k) mid[k] = 0.5 * (c.box.lo[k] + c.box.hi[k]);
        std::vector<Cell> ch(8);
        size_t total = 0;
        for (int o = 0; o < 8; ++o) {
          ch[o].depth = c.depth + 1;
          for (int k = 0; k < 3; ++k) {
            bool up = (o >> k) & 1;
            ch[o].box.lo[k] = up ? mid[k] : c.box.lo[k];
            ch[o].box.hi[k] = up ? c.box.hi[k] : mid[k];
          }
        }
        for (int32_t t : c.tris) {
          const Box& b = soup.tri_box[t];
          for (int o = 0; o < 8; ++o)
            if (ch[o].box.overlaps(b)) {
              ch[o].tris.push_back(t);
              ++total;
            }
        }
        if (total <= 4 * c.tris.size()) {
          kids[ci] = std::move(ch);
          return;
        }
      }
      is_critical_leaf[ci] = 1;
    });
    std::vector<Cell> next;
    for (size_t ci = 0; ci < level.size(); ++ci) {
      if (is_critical_leaf[ci]) {
        critical.push_back(std::move(level[ci].tris));
        stats.max_depth = std::max<int64_t>(stats.max_depth, level[ci].depth);
      }
      for (auto& k : kids[ci]) {
        ++stats.cells;
        if (k.tris.size() >= 2) next.push_back(std::move(k));
      }
    }
    level = std::move(next);
  }
  stats.critical_cells = static_cast<int64_t>(critical.size());

  std::vector<std::vector<std::pair<int32_t, int32_t>>> local(critical.size());
  parallel_for(static_cast<int64_t>(critical.size()), threads, [&](int64_t i) {
    auto& tris = critical[i];
    std::sort(tris.begin(), tris.end());  // primitive ranges are contiguous in triangle ids
    auto& out = local[i];
    // end of each primitive's block in the sorted list
    std::vector<size_t> block_end(tris.size());
    for (size_t a = tris.size(); a-- > 0;)
      block_end[a] = (a + 1 < tris.size() && soup.tri_prim[tris[a + 1]] == soup.tri_prim[tris[a]])
                         ? block_end[a + 1]
                         : a + 1;
    for (size_t a = 0; a < tris.size(); ++a) {
      const Box& ba = soup.tri_box[tris[a]];
      for (size_t b = block_end[a]; b < tris.size(); ++b)
        if (ba.overlaps(soup.tri_box[tris[b]])) out.push_back({tris[a], tris[b]});
    }
  });
  size_t total = 0;
  for (auto& l : local) total += l.size();
  pairs.reserve(total);
  for (auto& l : local) pairs.insert(pairs.end(), l.begin(), l.end());
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

}  // namespace ncsg
