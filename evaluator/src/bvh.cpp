#include "bvh.hpp"

#include <algorithm>
#include <cmath>

namespace ncsg {

void Bvh::build(const std::vector<Box>& boxes, int32_t begin, int32_t end) {
  nodes_.clear();
  items_.clear();
  if (end <= begin) return;
  items_.resize(end - begin);
  for (int32_t i = begin; i < end; ++i) items_[i - begin] = i;
  nodes_.reserve(2 * (end - begin) / 2 + 2);
  nodes_.push_back(Node());
  build_rec(boxes, 0, end - begin, 0);
}

int32_t Bvh::build_rec(const std::vector<Box>& boxes, int32_t lo, int32_t hi, int depth) {
  // node 0 (or the slot reserved by the parent) is filled here; returns nothing useful
  // Implementation: iterative-ish recursion with explicit slots.
  struct Task { int32_t node, lo, hi, depth; };
  std::vector<Task> tasks;
  tasks.push_back({0, lo, hi, depth});
  while (!tasks.empty()) {
    Task t = tasks.back();
    tasks.pop_back();
    Box b = Box::empty();
    Box cb = Box::empty();  // box of centroids
    for (int32_t i = t.lo; i < t.hi; ++i) {
      const Box& x = boxes[items_[i]];
      b.add(x);
      double c[3] = {0.5 * (x.lo[0] + x.hi[0]), 0.5 * (x.lo[1] + x.hi[1]),
                     0.5 * (x.lo[2] + x.hi[2])};
      cb.add(c);
    }
    nodes_[t.node].box = b;
    int32_t n = t.hi - t.lo;
    int axis = 0;
    double ext = cb.hi[0] - cb.lo[0];
    for (int k = 1; k < 3; ++k)
      if (cb.hi[k] - cb.lo[k] > ext) { ext = cb.hi[k] - cb.lo[k]; axis = k; }
    if (n <= 4 || t.depth >= 100 || !(ext > 0)) {
      nodes_[t.node].first = t.lo;
      nodes_[t.node].count = n;
      continue;
    }
    int32_t mid = t.lo + n / 2;
    std::nth_element(items_.begin() + t.lo, items_.begin() + mid, items_.begin() + t.hi,
                     [&](int32_t x, int32_t y) {
                       double cx = boxes[x].lo[axis] + boxes[x].hi[axis];
                       double cy = boxes[y].lo[axis] + boxes[y].hi[axis];
                       return cx != cy ? cx < cy : x < y;
                     });
    int32_t left = static_cast<int32_t>(nodes_.size());
    nodes_.push_back(Node());
    nodes_.push_back(Node());
    nodes_[t.node].first = left;
    nodes_[t.node].count = 0;
    tasks.push_back({left, t.lo, mid, t.depth + 1});
    tasks.push_back({left + 1, mid, t.hi, t.depth + 1});
  }
  return 0;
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
