// The general path: evaluation without general-position assumptions, used when the ordinary
// pipeline meets a configuration it does not handle (coplanar faces of different primitives
// overlapping, intersection curves through vertices or along edges, coincident intersection
// points). Every decision stays exact.
//
//  * Intersections: every candidate pair's closed intersection, as pieces of positive length
//    (tri_tri_general): for non-coplanar faces the common segment (endpoints input vertices
//    or edge-plane points), for coplanar ones the parts of each one's edges inside the other
//    (endpoints input vertices, or crossings of two coplanar edges: the LPI of one edge with
//    an extra plane through the other edge and a point off the common plane).
//  * Point identity: all points (input vertices of all primitives included) with exactly equal
//    coordinates are one point (the smallest id), whatever their construction.
//  * Crossings of segments inside a face: three-plane points of the face's plane and the two
//    segments' cutting planes (triangle or extra planes), merged the same way.
//  * Tessellation of every touched face (exact CDT, overlapping and boundary constraints
//    allowed), classification by classify_general, output with coincident copies once,
//    pseudo-intersections dropped (prune_faces) and T-junctions split exactly (a point lying
//    inside an output edge splits it).
//  * Trimming: `pairs` are the ordinary path's trimmed candidate pairs and `dead` its dead
//    triangles (trim.hpp: every part of them is discarded, whatever the configuration, since
//    their labels come from primitives whose triangles their boxes do not meet), to which
//    the exposed faces are added (mark_exposed_faces, trim.hpp: faces every other primitive
//    near them lies behind, whose primitive fixes the tree there); dead faces get no pieces,
//    are not tessellated and are discarded.
//  * Pseudo-intersections from the grid (`kills`, cell_trim.hpp; may be null): a piece on a
//    face f of a clean primitive P, where f meets no coplanar face, lying in cells killed for
//    P (the membership does not depend on P there, and nothing coincides with f: every point
//    of f there is discarded) is dropped before its crossings are sought. Both sides of it
//    are discarded, so a group that holds one has one decision all over, the one its own
//    labels give; it carries no labels to its neighbours (classify.cpp, dropped_boxes).
//  * Winding numbers: primitives flagged in `winding` (self-intersecting; their own face
//    pairs are among `pairs`) are ray-tested against themselves too, and every label is a
//    winding number compared with the primitive's threshold (classify.cpp).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "bvh.hpp"
#include "cell_trim.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"

namespace ncsg {

struct GeneralStats {
  int64_t segments = 0;         // pieces from the pair tests (on faces)
  int64_t flat_patch_pieces = 0;  // edges inside a flat patch not clipped by coplanar pair tests
  int64_t one_sided_pieces = 0;  // along another primitive's edge whose surface stays on a
                                 // side of the face where P fixes the tree (dropped)
  int64_t coplanar_pieces = 0;  // of them from coplanar pairs
  int64_t points = 0;           // implicit points constructed
  int64_t merged_points = 0;    // of them equal to another (an exact test; ids merged)
  int64_t merged_by_planes = 0;  // keys named by the same three planes (or edge and plane) as a constructed point
                                 // (its copies: not constructed, no arithmetic)
  int64_t crossings = 0;        // crossing points inside faces
  int64_t covered_parts = 0;    // parts of pieces inside a lower primitive's face: dropped
  int64_t killed_pieces = 0;    // pieces in cells killed for the face's primitive: dropped
  int64_t convex_killed_pieces = 0;  // pieces inside or outside a convex primitive fixing the tree: dropped
  int64_t touched_faces = 0;
  int64_t exposed_faces = 0;  // dead by mark_exposed_faces (trim.hpp), beyond the trimmed ones
  int64_t groups = 0;
  int64_t covered_groups = 0;  // of them on a face of a lower primitive: discarded, no ray
  int64_t killed_groups = 0;   // of them in cells killed for the face's primitive: discarded, no ray
  int64_t mixed_groups = 0;    // of them that may hold a dropped piece: they carry no labels
  int64_t carried_groups = 0;  // of them labelled across a simple piece from a neighbour, no ray
  int64_t rays = 0;
  int64_t explicit_rays = 0;  // of them from an origin with double coordinates
  int64_t tjunction_splits = 0;
  int64_t pseudo_pieces = 0;
  int64_t retessellated_faces = 0;  // output triangles split at points inside their edges
  // sub-phase times (microseconds): pair tests, points (construction and merging),
  // crossings, tessellation, classification, output (pruning, T-junction split, writing)
  int64_t us_pieces = 0, us_points = 0, us_crossings = 0, us_tessellate = 0, us_classify = 0,
          us_output = 0;
  // (set by the caller, ncsg.cpp: the ordinary path's attempt before it met what it does not
  // handle, and the pairs listed again for this path)
  int64_t us_ordinary_attempt = 0, us_pairs = 0;
};

void evaluate_general(const Soup& soup, const std::vector<Bvh>& bvhs, const CsgTree& tree,
                      const std::vector<std::pair<int32_t, int32_t>>& pairs,
                      const std::vector<uint8_t>& active, const std::vector<int32_t>& nb_begin,
                      const std::vector<int32_t>& nb_list, const std::vector<uint8_t>& trim_dead,
                      int threads, std::vector<double>& V, std::vector<int64_t>& F,
                      GeneralStats& st, const std::vector<uint8_t>* winding = nullptr,
                      const KillGrid* kills = nullptr, bool convex_kill = true);

}  // namespace ncsg
