// The validation pass: exact self-intersection test of every primitive (the cheap checks --
// coordinates, indices, closedness, orientation -- are done while building the soup).
#pragma once

#include <vector>

#include "bvh.hpp"
#include "mesh.hpp"

namespace ncsg {

// One BVH per primitive over its triangles (built here, reused for ray queries).
void build_bvhs(const Soup& soup, std::vector<Bvh>& bvhs, int threads);

// Throws InputError("primitive i 'name': self-intersecting (faces a and b intersect)") for
// the first primitive (in index order) whose triangles intersect other than along shared
// edges and vertices.
void check_self_intersections(const Soup& soup, const std::vector<Bvh>& bvhs, int threads);

// The self-intersections of every primitive: the pairs of its triangles that meet other than
// along shared edges and vertices (a mesh overlapping itself, overlapping components, folds,
// coincident faces). Such a primitive denotes the set where its winding number reaches its
// threshold (README "Winding numbers"), and its pairs join the intersection phase.
struct SelfIntersections {
  std::vector<uint8_t> prim;                        // per primitive: has such pairs
  std::vector<std::pair<int32_t, int32_t>> pairs;   // all of them (global triangle ids, x < y)
  int64_t star_certified = 0;  // primitives certified whole, without testing pairs
  bool any() const { return !pairs.empty(); }
};
// strict: throw as check_self_intersections does (the first primitive with a pair).
void find_self_intersections(const Soup& soup, const std::vector<Bvh>& bvhs, int threads,
                             bool strict, SelfIntersections& out);

}  // namespace ncsg
