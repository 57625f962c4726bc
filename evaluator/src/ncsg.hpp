// ncsg: the whole evaluation of a CSG tree of N triangle-mesh primitives in one pass.
//
//   validate  -- copy and check the input (mesh.cpp, validate.cpp)
//   octree    -- critical cells and candidate triangle pairs (octree.cpp)      [Sheng phase 1]
//   intersect -- exact intersection segments and crossings (intersect.cpp)     [Sheng phase 2]
//   tessellate-- exact constrained triangulation of intersected faces (tessellate.cpp)
//   classify  -- two-level grouping, rays, labels, decisions (classify.cpp)    [Sheng phase 3]
//   output    -- pseudo-intersections dropped, vertices merged, rounded once (output.cpp)
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mesh.hpp"

namespace ncsg {

struct EvalOptions {
  bool validate = true;  // the self-intersection check (the cheap checks always run)
  bool strict = false;   // refuse self-intersecting primitives (else: winding numbers)
  int threads = 0;       // 0: all cores
  bool trim = true;      // CSG-tree trimming of candidate pairs (trim.hpp)
  bool cell_trim = true; // trimming also per grid cell (cell_trim.hpp; with trim)
  bool octree = false;   // candidate pairs from the adaptive octree (else BVH pairs, trim.hpp)
  bool convex_kill = true;  // general path: drop pieces inside/outside convex operands (convex_kill.hpp)
};

struct EvalResult {
  std::vector<double> V;   // #V x 3
  std::vector<int64_t> F;  // #F x 3
  bool unbounded = false;
  int threads = 1;
  std::vector<std::pair<std::string, double>> phases;    // seconds
  std::vector<std::pair<std::string, int64_t>> counters;
  std::string general_reason;  // why the general path ran (empty: it did not)
};

// ops: the tree in postfix form, see CsgTree::build.
EvalResult evaluate(const std::vector<PrimInput>& prims,
                    const std::vector<std::pair<int32_t, int64_t>>& ops, const EvalOptions& opt);

const char* version_string();

}  // namespace ncsg
