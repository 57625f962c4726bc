#include "relevance.hpp"

#include <algorithm>
#include <limits>

namespace ncsg {

Box all_space() {
  Box b;
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = -std::numeric_limits<double>::infinity();
    b.hi[k] = std::numeric_limits<double>::infinity();
  }
  return b;
}

Box box_meet(const Box& a, const Box& b) {
  Box m;
  for (int k = 0; k < 3; ++k) {
    m.lo[k] = std::max(a.lo[k], b.lo[k]);
    m.hi[k] = std::min(a.hi[k], b.hi[k]);
    if (m.lo[k] > m.hi[k]) return Box::empty();
  }
  return m;
}

std::vector<Box> relevance_boxes(const Soup& soup, const CsgTree& tree) {
  const int32_t nn = tree.size();
  std::vector<Box> rel(soup.n_prims, Box::empty());
  if (nn == 0) return rel;
  // children of every node, in operand order (postfix: a node's operands come before it)
  std::vector<std::vector<int32_t>> kids(nn);
  for (int32_t i = 0; i < nn; ++i)
    if (tree.node(i).parent >= 0) kids[tree.node(i).parent].push_back(i);
  // bottom-up: a box holding each node's set
  std::vector<Box> set(nn);
  for (int32_t i = 0; i < nn; ++i) {
    const CsgNode& x = tree.node(i);
    switch (x.op) {
      case CsgOp::Leaf:
        set[i] = soup.inside_out[x.prim] ? all_space() : soup.prim_box[x.prim];
        break;
      case CsgOp::Union:
        set[i] = Box::empty();
        for (int32_t c : kids[i]) set[i].add(set[c]);
        break;
      case CsgOp::Intersection:
        set[i] = all_space();
        for (int32_t c : kids[i]) set[i] = box_meet(set[i], set[c]);
        break;
      case CsgOp::Difference: set[i] = set[kids[i][0]]; break;
      case CsgOp::Complement: set[i] = all_space(); break;
    }
  }
  // top-down: outside rel[i] the membership does not depend on node i's value
  std::vector<Box> down(nn, Box::empty());
  down[nn - 1] = all_space();
  for (int32_t i = nn - 1; i >= 0; --i) {
    const CsgNode& x = tree.node(i);
    const auto& ch = kids[i];
    const int32_t k = static_cast<int32_t>(ch.size());
    if (x.op == CsgOp::Intersection) {
      // (the other operands' common part, from prefix and suffix products)
      std::vector<Box> suffix(k + 1, all_space());
      for (int32_t j = k - 1; j >= 0; --j) suffix[j] = box_meet(suffix[j + 1], set[ch[j]]);
      Box prefix = all_space();
      for (int32_t j = 0; j < k; ++j) {
        down[ch[j]] = box_meet(down[i], box_meet(prefix, suffix[j + 1]));
        prefix = box_meet(prefix, set[ch[j]]);
      }
    } else if (x.op == CsgOp::Difference) {
      for (int32_t j = 0; j < k; ++j) down[ch[j]] = j == 0 ? down[i] : box_meet(down[i], set[ch[0]]);
    } else {
      for (int32_t c : ch) down[c] = down[i];
    }
    if (x.op == CsgOp::Leaf) rel[x.prim].add(down[i]);
  }
  return rel;
}

int64_t mark_dead_outside_relevance(const Soup& soup, const std::vector<Box>& rel,
                                    std::vector<uint8_t>& dead) {
  int64_t made = 0;
  for (int32_t p = 0; p < soup.n_prims; ++p)
    for (int32_t t = soup.prim_tbegin[p]; t < soup.prim_tbegin[p + 1]; ++t)
      if (!dead[t] && strictly_outside(soup.tri_box[t], rel[p])) {
        dead[t] = 1;
        ++made;
      }
  return made;
}

}  // namespace ncsg
