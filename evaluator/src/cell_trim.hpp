// CSG-tree trimming per grid cell (Sheng §6.1: common labels shared by a region, the CSG tree
// trimmed by them), finer than the per-triangle trimming of trim.hpp.
//
// A uniform grid is laid over the scene. For a primitive Q, a cell that no triangle of Q meets
// (a conservative triangle-cell filter: a cell Q's surface passes through is always marked)
// lies wholly on one side of Q's surface, and face-adjacent such cells lie on the same side: the
// untouched cells of Q's range fall into components, each labelled by one exact ray parity test
// (trim.hpp) or, when it reaches past Q's bounding box, as outside without one. If that label
// forces a node A of the CSG tree (CsgTree::forced_ancestor), the membership function does not
// depend on any primitive with all its leaves under A anywhere in the cell.
//
// A live triangle t of P all of whose cells are killed in that way, possibly by different
// primitives in different cells, is made dead: no part of it can be output (the membership
// does not depend on P at any point of t). The pipeline treats it exactly as the dead
// triangles of trim.hpp (pairs of two dead triangles are dropped, dead faces are neither
// tessellated nor flooded), so the result is unchanged, only cheaper; with many overlapping
// primitives (Ring with n spheres) most of the pseudo-intersections go this way.
//
// No epsilon decides anything: the triangle-cell test only filters, with a rigorous
// floating-point error bound on the side of "touches"; labels come from exact ray parity.
#pragma once

#include <cstdint>
#include <vector>

#include "bvh.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"

namespace ncsg {

struct CellTrimStats {
  int64_t cells = 0;          // grid cells
  int64_t dead_triangles = 0; // triangles made dead here (not already dead)
  int64_t rays = 0;           // component labels found by ray parity
  int64_t killer_nodes = 0;   // distinct forced CSG nodes used
};

// dead: per triangle, updated in place (live triangles may become dead, never the reverse).
// Returns false (and changes nothing) when no grid fits the scene (cells far below the
// coordinates' magnitude, or too many of them): trim.cpp then trims per triangle.
bool cell_trim(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
               std::vector<uint8_t>& dead, CellTrimStats& stats, int threads);

}  // namespace ncsg
