// The CSG tree's sparse evaluations against a plain evaluation of every node.
#include <algorithm>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "csg_tree.hpp"
#include "test_util.hpp"

using namespace ncsg;

namespace {

// A random postfix program over n_prims primitives (some used at two leaves, some unused),
// with n-ary unions, intersections, differences and complements.
std::vector<std::pair<int32_t, int64_t>> random_program(std::mt19937& rng, int n_prims, int leaves) {
  std::vector<std::pair<int32_t, int64_t>> ops;
  int depth = 0;  // operands on the stack
  for (int l = 0; l < leaves; ++l) {
    ops.push_back({0, static_cast<int64_t>(rng() % n_prims)});
    ++depth;
    while (depth >= 2 && rng() % 3 == 0) {
      const int k = 2 + static_cast<int>(rng() % std::min(depth - 1, 3));
      ops.push_back({1 + static_cast<int32_t>(rng() % 3), k});
      depth -= k - 1;
    }
    if (rng() % 7 == 0) ops.push_back({4, 0});
  }
  if (depth > 1) ops.push_back({1 + static_cast<int32_t>(rng() % 3), depth});
  return ops;
}

// The three-valued membership computed at every node, children before parents.
int dense_eval3(const CsgTree& t, const std::vector<int8_t>& label) {
  std::vector<int> val(t.size()), ntrue(t.size(), 0), nunk(t.size(), 0), first(t.size(), 0);
  int v = 0;
  for (int32_t i = 0; i < t.size(); ++i) {
    const CsgNode& x = t.node(i);
    const int a = ntrue[i], u = nunk[i];
    switch (x.op) {
      case CsgOp::Leaf: v = label[x.prim]; break;
      case CsgOp::Union: v = a > 0 ? 1 : u > 0 ? 2 : 0; break;
      case CsgOp::Intersection: v = a + u < x.nchild ? 0 : u > 0 ? 2 : 1; break;
      case CsgOp::Difference: v = first[i] == 0 || a > 0 ? 0 : first[i] == 2 || u > 0 ? 2 : 1; break;
      case CsgOp::Complement: v = a + u == 0 ? 1 : u > 0 ? 2 : 0; break;
    }
    if (x.parent < 0) continue;
    if (x.first_child && t.node(x.parent).op == CsgOp::Difference) first[x.parent] = v;
    else if (v == 1) ++ntrue[x.parent];
    else if (v == 2) ++nunk[x.parent];
  }
  return v;
}

}  // namespace

TEST(eval3_agrees_with_every_node_evaluated) {
  std::mt19937 rng(7);
  int checked = 0, unknown_results = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int np = 2 + static_cast<int>(rng() % 12);
    std::vector<uint8_t> inside_out(np);
    for (auto& f : inside_out) f = rng() % 5 == 0;
    CsgTree t;
    t.build(random_program(rng, np, 2 + static_cast<int>(rng() % 14)), np, inside_out);
    for (int q = 0; q < 20; ++q) {
      std::vector<int32_t> in, unk;
      for (int32_t p = 0; p < np; ++p) {
        const unsigned r = rng() % 6;
        if (r == 0) in.push_back(p);
        else if (r == 1) unk.push_back(p);
        else if (r == 2 && rng() % 2) {
          in.push_back(p);
          unk.push_back(p);  // in both: unknown wins
        }
      }
      const int32_t forced = rng() % 3 == 0 ? static_cast<int32_t>(rng() % np) : -1;
      const bool fv = rng() % 2;
      std::vector<int8_t> label(np);
      for (int32_t p = 0; p < np; ++p) label[p] = static_cast<int8_t>(inside_out[p]);
      for (int32_t p : in) label[p] = static_cast<int8_t>(!inside_out[p]);
      for (int32_t p : unk) label[p] = 2;
      if (forced >= 0) label[forced] = fv;
      const int want = dense_eval3(t, label);
      CHECK_EQ(t.eval3(in.data(), static_cast<int>(in.size()), unk.data(), static_cast<int>(unk.size()),
                       forced, fv),
               want);
      if (unk.empty()) {
        std::vector<int32_t> s = in;
        std::sort(s.begin(), s.end());
        s.erase(std::unique(s.begin(), s.end()), s.end());
        CHECK_EQ(static_cast<int>(t.eval(s.data(), static_cast<int>(s.size()), forced, fv)), want);
      }
      ++checked;
      unknown_results += want == 2;
    }
  }
  std::printf("  %d queries, %d unknown\n", checked, unknown_results);
  CHECK(unknown_results > 0);
}

int main() { return run_all_tests(); }
