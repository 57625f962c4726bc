// The CSG tree as a postfix program, and its membership function evaluated sparsely.
//
// A point's labels are given as the set S of primitives whose mesh encloses it (odd
// crossing parity); every other primitive is "far" (its label is what it is far away:
// outside, or inside for an inside-out primitive). The membership of a point is the tree's
// Boolean function of the leaves' labels. Evaluating it for a small S costs
// O(|S| * depth), not O(tree size): only the nodes on the paths from the changed leaves to the
// root are recomputed, each from its children's count of true values (kept for the all-far
// configuration and adjusted by the changed children).
#pragma once

#include <cstdint>
#include <vector>

namespace ncsg {

enum class CsgOp : int32_t { Leaf = 0, Union = 1, Intersection = 2, Difference = 3, Complement = 4 };

struct CsgNode {
  CsgOp op;
  int32_t prim;     // Leaf: primitive index
  int32_t parent;   // -1 for the root
  int32_t nchild;
  bool first_child;  // this node is the first operand of its parent
};

class CsgTree {
 public:
  // ops: pairs (op, arg) in postfix order; Leaf: arg = primitive; n-ary ops: arg = number of
  // operands (popped from the stack in order); Complement: arg ignored.
  void build(const std::vector<std::pair<int32_t, int64_t>>& ops, int n_prims,
             const std::vector<uint8_t>& inside_out);

  // Membership with the primitives in `inside` (sorted, unique) enclosing the point, every
  // other far, except primitive `forced` (if >= 0) whose label is `forced_value`.
  bool eval(const int32_t* inside, int n, int32_t forced, bool forced_value) const;
  // The same in Kleene's three-valued logic, with the primitives in `unknown` of unknown label:
  // 0 or 1 when the membership is that for every label they may have, else 2. Sparse as eval
  // (which is this with no unknown primitive).
  int eval3(const int32_t* inside, int n, const int32_t* unknown, int nu, int32_t forced,
            bool forced_value) const;
  bool eval_far() const { return far_.empty() ? false : far_[root_]; }

  int32_t size() const { return static_cast<int32_t>(nodes_.size()); }
  // postfix order: children before their parent; the root is the last node
  const CsgNode& node(int32_t i) const { return nodes_[i]; }
  const std::vector<int32_t>& leaves_of(int32_t prim) const { return prim_leaves_[prim]; }
  bool uses(int32_t prim) const { return !prim_leaves_[prim].empty(); }

  // Trimming (Sheng §6.1): the highest node whose value is fixed when primitive `prim` encloses
  // (`enclosed`) or does not enclose the point (of a primitive at several leaves, the largest
  // of the nodes its leaves fix); -1 if not even a parent is fixed. Every primitive all of
  // whose leaves lie in that node's subtree is irrelevant wherever prim's label is that value.
  int32_t forced_ancestor(int32_t prim, bool enclosed) const;
  // all leaves of prim lie in the subtree of node (postfix range [lo, node])
  bool leaves_under(int32_t prim, int32_t node) const;
  // For a primitive with any number of leaves: per leaf, the highest node fixed when prim's
  // membership (its leaves' value, not its mesh's enclosure) is `value` (leaves fixing none
  // omitted). The tree's value does not depend on a primitive all of whose leaves lie under
  // these nodes (leaves_under_any) wherever prim's membership is that value.
  std::vector<int32_t> fixed_nodes(int32_t prim, bool value) const;
  bool leaves_under_any(int32_t prim, const std::vector<int32_t>& nodes) const;

 private:
  std::vector<CsgNode> nodes_;
  std::vector<uint8_t> far_;          // node value with every leaf far
  std::vector<int32_t> far_count_;    // true children (Difference: among the rest) when far
  std::vector<uint8_t> first_far_;    // Difference: far value of the first operand
  std::vector<std::vector<int32_t>> prim_leaves_;
  std::vector<uint8_t> leaf_far_;     // per primitive
  int32_t root_ = -1;
  std::vector<int32_t> sub_lo_;       // postfix: the subtree of node i is [sub_lo_[i], i]
  int node_value3(int32_t n, int32_t ntrue, int32_t nunk, int first) const;
  int32_t fixed_top(int32_t leaf, bool value) const;
};

}  // namespace ncsg
