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

}  // namespace ncsg
