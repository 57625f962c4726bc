// The adaptive octree of Sheng §4.1 over all primitives' triangles: a cell holding triangles
// of at least two primitives (a critical cell) is subdivided until it holds few triangles or
// reaches the maximum depth. Candidate pairs for the exact triangle-triangle test are the
// pairs of triangles of different primitives sharing a critical leaf cell (deduplicated).
// Triangles are placed by their closed bounding boxes, so no intersecting pair is missed.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "mesh.hpp"

namespace ncsg {

struct OctreeStats {
  int64_t cells = 0;           // all cells created
  int64_t critical_cells = 0;  // critical leaf cells
  int64_t max_depth = 0;
  int64_t active_prims = 0;    // primitives whose box meets another primitive's box
};

// For each primitive, the primitives whose bounding boxes meet its own (CSR, ascending);
// prim_active[p] is set when that list is not empty.
void primitive_overlaps(const Soup& soup, std::vector<int32_t>& begin, std::vector<int32_t>& list,
                        std::vector<uint8_t>& prim_active);

// Pairs (t1 < t2) of triangles of different active primitives whose boxes overlap inside
// some critical cell; sorted and unique.
std::vector<std::pair<int32_t, int32_t>> octree_candidate_pairs(const Soup& soup,
                                                                const std::vector<uint8_t>& prim_active,
                                                                OctreeStats& stats, int threads);

}  // namespace ncsg
