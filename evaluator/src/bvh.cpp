#include "bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "parallel.hpp"

namespace ncsg {

namespace {

// 21 bits of x spread to every third bit of 63.
inline uint64_t spread3(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace

// Morton order of the box centres (21 bits per axis over the centres' box), ties by item id:
// one sort, then every node is a contiguous range of that order split at its highest
// differing code bit (a radix tree, as in LBVH builds; depth <= 63 + log2 of the items
// sharing one code), so no per-node partitioning pass is needed. The order is a filter
// only: any tree over the same boxes gives the same query answers.
void Bvh::build(const std::vector<Box>& boxes, int32_t begin, int32_t end, int threads) {
  nodes_.clear();
  items_.clear();
  if (end <= begin) return;
  const int32_t n = end - begin;
  // box of the doubled centres (lo + hi: no rounding concerns, a filter only)
  double clo[3], chi[3];
  for (int k = 0; k < 3; ++k) {
    clo[k] = std::numeric_limits<double>::infinity();
    chi[k] = -std::numeric_limits<double>::infinity();
  }
  for (int32_t i = begin; i < end; ++i)
    for (int k = 0; k < 3; ++k) {
      double c = boxes[i].lo[k] + boxes[i].hi[k];
      clo[k] = std::min(clo[k], c);
      chi[k] = std::max(chi[k], c);
    }
  double scale[3];
  for (int k = 0; k < 3; ++k) {
    double ext = chi[k] - clo[k];
    scale[k] = ext > 0 && std::isfinite(ext) ? 2097151.0 / ext : 0.0;
  }
  std::vector<std::pair<uint64_t, int32_t>> order(n);
  parallel_for(n, threads, [&](int64_t i) {
    const Box& b = boxes[begin + i];
    uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
      double q = (b.lo[k] + b.hi[k] - clo[k]) * scale[k];
      uint64_t u = q > 0 ? static_cast<uint64_t>(std::min(q, 2097151.0)) : 0;
      code |= spread3(u) << k;
    }
    order[i] = {code, begin + static_cast<int32_t>(i)};
  }, 4096);
  parallel_sort(order, threads);
  items_.resize(n);
  for (int32_t i = 0; i < n; ++i) items_[i] = order[i].second;
  // nodes: children after their parent (left = first, right = first + 1), leaves of <= 4
  struct Range { int32_t lo, hi; };
  std::vector<Range> range;
  nodes_.reserve(n / 2 + 2);
  range.reserve(n / 2 + 2);
  nodes_.push_back(Node());
  range.push_back({0, n});
  for (size_t x = 0; x < nodes_.size(); ++x) {
    Range r = range[x];
    int32_t m = r.hi - r.lo;
    if (m <= 4) {
      nodes_[x].first = r.lo;
      nodes_[x].count = m;
      continue;
    }
    // split where the highest differing bit of the range's codes changes (a spatial split:
    // each child is one half of an octree-like cell, so boxes stay compact); equal codes: halve
    uint64_t ca = order[r.lo].first, cb = order[r.hi - 1].first;
    int32_t mid = r.lo + m / 2;
    if (ca != cb) {
      int bit = 63 - __builtin_clzll(ca ^ cb);
      mid = static_cast<int32_t>(
          std::partition_point(order.begin() + r.lo, order.begin() + r.hi,
                               [&](const std::pair<uint64_t, int32_t>& e) { return !((e.first >> bit) & 1); }) -
          order.begin());
    }
    int32_t left = static_cast<int32_t>(nodes_.size());
    nodes_[x].first = left;
    nodes_[x].count = 0;
    nodes_.push_back(Node());
    nodes_.push_back(Node());
    range.push_back({r.lo, mid});
    range.push_back({mid, r.hi});
  }
  // boxes bottom-up (a child's index is larger than its parent's)
  for (size_t x = nodes_.size(); x-- > 0;) {
    Node& nd = nodes_[x];
    Box b = Box::empty();
    if (nd.count) {
      for (int32_t i = 0; i < nd.count; ++i) b.add(boxes[items_[nd.first + i]]);
    } else {
      b = nodes_[nd.first].box;
      b.add(nodes_[nd.first + 1].box);
    }
    nd.box = b;
  }
}

void Bvh::node_unions(const std::vector<Box>& boxes, std::vector<Box>& out) const {
  out.assign(nodes_.size(), Box::empty());
  for (size_t x = nodes_.size(); x-- > 0;) {  // (children after their parent)
    const Node& nd = nodes_[x];
    Box& b = out[x];
    if (nd.count) {
      for (int32_t i = 0; i < nd.count; ++i) {
        const Box& c = boxes[items_[nd.first + i]];
        if (c.valid()) b.add(c);
      }
    } else {
      b = out[nd.first];
      b.add(out[nd.first + 1]);
    }
  }
}

void Bvh::self_pair_tasks(size_t want, std::vector<NodePair>& tasks) const {
  tasks.clear();
  if (nodes_.empty()) return;
  // breadth-first over the self traversal (the expansion rules of self_pairs_from), one
  // level at a time, until there are enough parts or only leaf pairs are left
  std::vector<NodePair> next;
  tasks.push_back({0, 0});
  for (;;) {
    bool grew = false;
    next.clear();
    for (auto [a, b] : tasks) {
      const Node &na = nodes_[a], &nb = nodes_[b];
      if (!na.box.overlaps(nb.box)) continue;
      if (na.count && nb.count) {
        next.push_back({a, b});
        continue;
      }
      grew = true;
      if (a == b) {
        int32_t l = na.first, r = na.first + 1;
        next.push_back({l, l});
        next.push_back({r, r});
        next.push_back({l, r});
      } else if (na.count) {
        next.push_back({a, nb.first});
        next.push_back({a, nb.first + 1});
      } else {
        next.push_back({na.first, b});
        next.push_back({na.first + 1, b});
      }
    }
    tasks.swap(next);
    if (!grew || tasks.size() >= want) return;
  }
}

bool Bvh::segment_meets_box(const double* p, const double* q, const Box& b, double slack) {
  // Slab test on the box grown by `slack`; conservative for any reasonable slack (the
  // rounding of this test is far below the slack the callers use).
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    double lo = b.lo[k] - slack, hi = b.hi[k] + slack;
    double d = q[k] - p[k];
    if (d == 0) {
      if (p[k] < lo || p[k] > hi) return false;
      continue;
    }
    double ta = (lo - p[k]) / d, tb = (hi - p[k]) / d;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace ncsg
