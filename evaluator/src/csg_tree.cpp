#include "csg_tree.hpp"

#include <algorithm>

#include "mesh.hpp"

namespace ncsg {

void CsgTree::build(const std::vector<std::pair<int32_t, int64_t>>& ops, int n_prims,
                    const std::vector<uint8_t>& inside_out) {
  nodes_.clear();
  sub_lo_.clear();
  prim_leaves_.assign(n_prims, {});
  leaf_far_.assign(inside_out.begin(), inside_out.end());
  std::vector<int32_t> stack;
  for (auto [op, arg] : ops) {
    int32_t id = static_cast<int32_t>(nodes_.size());
    CsgNode node{static_cast<CsgOp>(op), -1, -1, 0, false};
    if (op == static_cast<int32_t>(CsgOp::Leaf)) {
      if (arg < 0 || arg >= n_prims) throw InputError("CSG tree: leaf refers to a missing primitive");
      node.prim = static_cast<int32_t>(arg);
      prim_leaves_[arg].push_back(id);
      nodes_.push_back(node);
      sub_lo_.resize(nodes_.size(), -1);
      sub_lo_[id] = id;
      stack.push_back(id);
      continue;
    }
    int64_t k;
    if (op == static_cast<int32_t>(CsgOp::Complement)) k = 1;
    else if (op >= 1 && op <= 3) k = arg;
    else throw InputError("CSG tree: unknown operation code");
    if (k < 1 || k > static_cast<int64_t>(stack.size()))
      throw InputError("CSG tree: operation with a wrong number of operands");
    node.nchild = static_cast<int32_t>(k);
    nodes_.push_back(node);
    sub_lo_.resize(nodes_.size(), -1);
    sub_lo_[id] = sub_lo_[stack[stack.size() - k]];
    for (int64_t i = 0; i < k; ++i) {
      int32_t c = stack[stack.size() - k + i];
      nodes_[c].parent = id;
      nodes_[c].first_child = (i == 0);
    }
    stack.resize(stack.size() - k);
    stack.push_back(id);
  }
  if (stack.size() != 1) throw InputError("CSG tree: the program does not leave exactly one node");
  root_ = stack[0];
  if (root_ != static_cast<int32_t>(nodes_.size()) - 1) throw InputError("CSG tree: malformed program");
  // far values
  int32_t n = static_cast<int32_t>(nodes_.size());
  far_.assign(n, 0);
  far_count_.assign(n, 0);
  first_far_.assign(n, 0);
  for (int32_t i = 0; i < n; ++i) {
    const CsgNode& x = nodes_[i];
    if (x.op == CsgOp::Leaf) far_[i] = leaf_far_[x.prim];
    else far_[i] = node_value3(i, far_count_[i], 0, first_far_[i]) == 1;
    if (x.parent >= 0) {
      bool into_first = x.first_child && nodes_[x.parent].op == CsgOp::Difference;
      if (into_first) first_far_[x.parent] = far_[i];
      else far_count_[x.parent] += far_[i];
    }
  }
}

int32_t CsgTree::forced_ancestor(int32_t prim, bool enclosed) const {
  // (every leaf of prim takes its value, and each leaf alone fixes its fixed_top: of several
  // leaves, merged equivalent operands, the node with the most leaves under it is taken)
  const bool v = enclosed != static_cast<bool>(leaf_far_[prim]);
  int32_t best = -1;
  for (int32_t l : prim_leaves_[prim]) {
    const int32_t t = fixed_top(l, v);
    if (t >= 0 && (best < 0 || t - sub_lo_[t] > best - sub_lo_[best])) best = t;
  }
  return best;
}

std::vector<int32_t> CsgTree::fixed_nodes(int32_t prim, bool value) const {
  std::vector<int32_t> tops;
  for (int32_t l : prim_leaves_[prim]) {
    int32_t t = fixed_top(l, value);
    if (t >= 0) tops.push_back(t);
  }
  return tops;
}

bool CsgTree::leaves_under_any(int32_t prim, const std::vector<int32_t>& nodes) const {
  if (nodes.empty() || prim_leaves_[prim].empty()) return false;
  for (int32_t l : prim_leaves_[prim]) {
    bool under = false;
    for (int32_t n : nodes) under = under || (l >= sub_lo_[n] && l <= n);
    if (!under) return false;
  }
  return true;
}

// The highest node fixed by leaf n's value v (-1: not even its parent).
int32_t CsgTree::fixed_top(int32_t n, bool v) const {
  int32_t top = -1;
  while (nodes_[n].parent >= 0) {
    const CsgNode& c = nodes_[n];
    int32_t p = c.parent;
    bool forced;
    switch (nodes_[p].op) {
      case CsgOp::Union: forced = v; break;                     // a true operand: true
      case CsgOp::Intersection: forced = !v; v = false; break;  // a false operand: false
      case CsgOp::Difference:
        forced = c.first_child ? !v : v;  // first false, or a subtracted one true: false
        v = false;
        break;
      case CsgOp::Complement: forced = true; v = !v; break;
      default: forced = false;
    }
    if (!forced) break;
    top = p;
    n = p;
  }
  return top;
}

bool CsgTree::leaves_under(int32_t prim, int32_t node) const {
  if (node < 0 || prim_leaves_[prim].empty()) return false;
  for (int32_t l : prim_leaves_[prim])
    if (l < sub_lo_[node] || l > node) return false;
  return true;
}

namespace {
// eval3's per-thread scratch: per node, a stamp (touched by the current query), the true and
// unknown children added to the all-far counts, and the three-valued values
struct Scratch {
  std::vector<uint32_t> stamp;
  std::vector<int32_t> dtrue, dunk;
  std::vector<int8_t> first, val;
  std::vector<int32_t> dirty;
  uint32_t cur = 0;
};
thread_local Scratch g_scratch;
}  // namespace

// (two-valued: no unknown primitive, so the three-valued result is 0 or 1)
bool CsgTree::eval(const int32_t* inside, int n, int32_t forced, bool forced_value) const {
  return eval3(inside, n, nullptr, 0, forced, forced_value) == 1;
}

int CsgTree::node_value3(int32_t n, int32_t ntrue, int32_t nunk, int first) const {
  const CsgNode& x = nodes_[n];
  switch (x.op) {
    case CsgOp::Union: return ntrue > 0 ? 1 : nunk > 0 ? 2 : 0;
    case CsgOp::Intersection: return ntrue + nunk < x.nchild ? 0 : nunk > 0 ? 2 : 1;
    case CsgOp::Difference:  // (the counts are of the subtracted operands)
      return first == 0 || ntrue > 0 ? 0 : first == 2 || nunk > 0 ? 2 : 1;
    case CsgOp::Complement: return ntrue + nunk == 0 ? 1 : nunk > 0 ? 2 : 0;
    default: return 0;
  }
}

int CsgTree::eval3(const int32_t* inside, int n, const int32_t* unknown, int nu, int32_t forced,
                   bool forced_value) const {
  // (sparse: only the changed leaves' paths are recomputed, from the all-far counts of true
  // children; unknown children counted apart, far values are never unknown)
  Scratch& s = g_scratch;
  const size_t nn = nodes_.size();
  if (s.stamp.size() < nn) {
    s.stamp.assign(nn, 0);
    s.dtrue.assign(nn, 0);
    s.dunk.assign(nn, 0);
    s.first.assign(nn, 0);
    s.val.assign(nn, 0);
    s.cur = 0;
  }
  if (++s.cur == 0) {
    std::fill(s.stamp.begin(), s.stamp.end(), 0);
    s.cur = 1;
  }
  s.dirty.clear();
  auto change_leaves = [&](int32_t prim, int8_t value) {
    for (int32_t l : prim_leaves_[prim]) {
      for (int32_t node = l; node >= 0 && s.stamp[node] != s.cur; node = nodes_[node].parent) {
        s.stamp[node] = s.cur;
        s.dtrue[node] = 0;
        s.dunk[node] = 0;
        s.first[node] = static_cast<int8_t>(first_far_[node]);
        s.dirty.push_back(node);
      }
      s.val[l] = value;
    }
  };
  // (precedence: unknown over inside, the forced one over both)
  for (int i = 0; i < n; ++i) change_leaves(inside[i], static_cast<int8_t>(!leaf_far_[inside[i]]));
  for (int i = 0; i < nu; ++i) change_leaves(unknown[i], 2);
  if (forced >= 0) change_leaves(forced, static_cast<int8_t>(forced_value));
  if (s.dirty.empty()) return far_[root_];
  std::sort(s.dirty.begin(), s.dirty.end());  // postfix: children before parents
  for (int32_t node : s.dirty) {
    const CsgNode& x = nodes_[node];
    const int v = x.op == CsgOp::Leaf
                      ? s.val[node]
                      : node_value3(node, far_count_[node] + s.dtrue[node], s.dunk[node], s.first[node]);
    s.val[node] = static_cast<int8_t>(v);
    const int f = far_[node];
    if (x.parent < 0 || v == f) continue;
    if (x.first_child && nodes_[x.parent].op == CsgOp::Difference) {
      s.first[x.parent] = static_cast<int8_t>(v);
    } else {
      s.dtrue[x.parent] += (v == 1) - (f == 1);
      s.dunk[x.parent] += v == 2;
    }
  }
  return s.val[root_];
}

}  // namespace ncsg
