// A bounding-volume hierarchy over one primitive's triangle boxes (flat arrays). Used for the
// self-intersection check of the validation pass and to accelerate ray queries.
//
// All tests on boxes are conservative filters only (a box test may say "maybe" for a triangle
// that is then rejected by an exact predicate); they never decide a geometric question.
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"

namespace ncsg {

class Bvh {
 public:
  struct Node {
    Box box;
    int32_t first;  // leaf: first item; inner: left child (right child = left + 1)
    int32_t count;  // leaf: number of items (> 0); inner: 0
  };

  // Build over items[begin, end) with their boxes (indexed by item id).
  void build(const std::vector<Box>& boxes, int32_t begin, int32_t end, int threads = 1);
  bool empty() const { return nodes_.empty(); }

  // Calls fn(item) for every item whose box meets the closed box b.
  template <class F>
  void query_box(const Box& b, F&& fn) const {
    walk([&](const Box& nb) { return nb.overlaps(b); },
         [&](int32_t item) { fn(item); return false; });
  }

  // Some item's box (boxes indexed by item id) meets the closed box b.
  bool any_overlap(const std::vector<Box>& boxes, const Box& b) const {
    return walk([&](const Box& nb) { return nb.overlaps(b); },
                [&](int32_t item) { return boxes[item].overlaps(b); });
  }

  // Calls fn(item) for every item whose box (grown by `slack`) meets the segment p-q.
  template <class F>
  void query_segment(const double* p, const double* q, double slack, F&& fn) const {
    walk([&](const Box& nb) { return segment_meets_box(p, q, nb, slack); },
         [&](int32_t item) { fn(item); return false; });
  }

  // Depth-first over the nodes whose box passes enter(box); leaf(item) is called for the
  // items of those leaves and stops the walk by returning true (the result then is true).
  template <class Enter, class Leaf>
  bool walk(Enter&& enter, Leaf&& leaf) const {
    if (nodes_.empty()) return false;
    int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp) {
      const Node& n = nodes_[stack[--sp]];
      if (!enter(n.box)) continue;
      if (n.count) {
        for (int32_t i = 0; i < n.count; ++i)
          if (leaf(items_[n.first + i])) return true;
      } else {
        stack[sp++] = n.first;
        stack[sp++] = n.first + 1;
      }
    }
    return false;
  }

  // Calls fn(a, b) once for every unordered pair of distinct items whose boxes meet.
  template <class F>
  void self_pairs(const std::vector<Box>& boxes, F&& fn) const {
    if (!nodes_.empty()) self_pairs_from({0, 0}, boxes, fn);
  }

  // The same split into independent parts (for threads): the node pairs of the first levels
  // of the self traversal whose boxes meet, at least `want` of them where the tree has that
  // many; self_pairs_from over all of them reports every pair exactly once.
  using NodePair = std::pair<int32_t, int32_t>;
  void self_pair_tasks(size_t want, std::vector<NodePair>& tasks) const;
  template <class F>
  void self_pairs_from(NodePair start, const std::vector<Box>& boxes, F&& fn) const;

  // Calls fn(x, y) for every item x of this tree and y of `o` whose boxes meet (dual
  // traversal, deterministic order).
  template <class F>
  void cross_pairs(const Bvh& o, const std::vector<Box>& boxes, F&& fn) const;

  // Per node, the union of its items' boxes in `boxes` (indexed by item id; empty boxes
  // add nothing): bounds of some other per-item box than the one the tree was built on.
  void node_unions(const std::vector<Box>& boxes, std::vector<Box>& out) const;

  // Dual traversal from the two roots: node pairs (a of this tree, b of o) for which
  // enter(a, b) holds are split (a leaf against an inner node descends the inner one), and
  // leaf(x, y) is called for every item pair of two leaves reached (deterministic order).
  template <class Enter, class Leaf>
  void dual_walk(const Bvh& o, Enter&& enter, Leaf&& leaf) const;
  const Node& node(int32_t i) const { return nodes_[i]; }

  static bool segment_meets_box(const double* p, const double* q, const Box& b, double slack);

 private:
  std::vector<Node> nodes_;
  std::vector<int32_t> items_;
};

template <class F>
void Bvh::self_pairs_from(NodePair start, const std::vector<Box>& boxes, F&& fn) const {
  // (a pair is pushed only when its boxes meet: most candidate pairs of a surface's self
  // traversal are neighbours' nodes that do not, and a push and pop cost more than the test)
  std::vector<NodePair> stack;
  stack.reserve(256);
  if (nodes_[start.first].box.overlaps(nodes_[start.second].box)) stack.push_back(start);
  auto push = [&](int32_t a, int32_t b) {
    if (nodes_[a].box.overlaps(nodes_[b].box)) stack.push_back({a, b});
  };
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    const Node& na = nodes_[a];
    const Node& nb = nodes_[b];
    if (na.count && nb.count) {
      const int32_t* ia = items_.data() + na.first;
      const int32_t* ib = items_.data() + nb.first;
      if (a == b) {
        for (int32_t i = 0; i < na.count; ++i)
          for (int32_t j = i + 1; j < na.count; ++j)
            if (boxes[ia[i]].overlaps(boxes[ia[j]])) fn(ia[i], ia[j]);
      } else {
        for (int32_t i = 0; i < na.count; ++i) {
          const Box& bx = boxes[ia[i]];
          if (!bx.overlaps(nb.box)) continue;
          for (int32_t j = 0; j < nb.count; ++j)
            if (bx.overlaps(boxes[ib[j]])) fn(ia[i], ib[j]);
        }
      }
    } else if (a == b) {
      int32_t l = na.first, r = na.first + 1;
      stack.push_back({l, l});
      stack.push_back({r, r});
      push(l, r);
    } else if (na.count) {  // a is a leaf, b is not: descend b
      push(a, nb.first);
      push(a, nb.first + 1);
    } else {
      push(na.first, b);
      push(na.first + 1, b);
    }
  }
}

template <class F>
void Bvh::cross_pairs(const Bvh& o, const std::vector<Box>& boxes, F&& fn) const {
  dual_walk(
      o, [&](int32_t a, int32_t b) { return nodes_[a].box.overlaps(o.nodes_[b].box); },
      [&](int32_t x, int32_t y) {
        if (boxes[x].overlaps(boxes[y])) fn(x, y);
      });
}

template <class Enter, class Leaf>
void Bvh::dual_walk(const Bvh& o, Enter&& enter, Leaf&& leaf) const {
  if (nodes_.empty() || o.nodes_.empty()) return;
  std::vector<std::pair<int32_t, int32_t>> stack;
  stack.reserve(64);
  stack.push_back({0, 0});
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    if (!enter(a, b)) continue;
    const Node& na = nodes_[a];
    const Node& nb = o.nodes_[b];
    if (na.count && nb.count) {
      for (int32_t i = 0; i < na.count; ++i)
        for (int32_t j = 0; j < nb.count; ++j) leaf(items_[na.first + i], o.items_[nb.first + j]);
    } else if (na.count) {
      stack.push_back({a, nb.first + 1});
      stack.push_back({a, nb.first});
    } else if (nb.count) {
      stack.push_back({na.first + 1, b});
      stack.push_back({na.first, b});
    } else {
      stack.push_back({na.first + 1, nb.first + 1});
      stack.push_back({na.first + 1, nb.first});
      stack.push_back({na.first, nb.first + 1});
      stack.push_back({na.first, nb.first});
    }
  }
}

}  // namespace ncsg
