// Data passed between the phases of the evaluation.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "tessellate.hpp"

namespace ncsg {

// The decision for a (sub-)face of primitive P: dropped, kept as it is, or kept reversed.
// It is kept iff the membership differs between the point just in front of it (P's label
// "outside") and just behind it (P "inside"); reversed when the front is the inside.
enum Decision : int8_t { kDiscard = 0, kKeep = 1, kFlip = 2 };

// The first tessellation of an intersected face: all its intersection segments inserted.
struct FaceTess {
  int32_t face = -1;
  int axis = 2;
  std::vector<SubTri> tris;
  // boundary pieces (face edge k, smaller point id, larger point id, sub-triangle), sorted
  std::vector<std::array<int32_t, 4>> bpieces;
  // the face's points (besides its corners), ascending, and the lines each lies on
  std::vector<int32_t> pids;
  std::vector<PointLines> plines;
  // primitives some of whose segments on this face were not inserted (pseudo-intersections
  // known before tessellating, Intersections::drop): sorted; their labels are not tracked
  // across this face (classify.cpp)
  std::vector<int32_t> dropped;
  // (sub-triangle, primitive): the sub-triangles such a left-out segment may cross, sorted
  std::vector<std::pair<int32_t, int32_t>> sub_dropped;

  int32_t find_piece(int k, int32_t p, int32_t q) const;
  // bpieces from tris (after the tessellation)
  void index_boundary_pieces();
};

// A face's points for the tessellation from (point id, line id) pairs (sorted here): each
// point once, with the lines it is known to lie on.
inline void add_points_with_lines(std::vector<std::pair<int32_t, int32_t>>& pl, TessInput& in) {
  std::sort(pl.begin(), pl.end());
  for (size_t i = 0; i < pl.size(); ++i) {
    if (i == 0 || pl[i].first != pl[i - 1].first) {
      in.points.push_back(pl[i].first);
      in.lines.push_back(no_lines());
    }
    add_line(in.lines.back(), pl[i].second);
  }
}

struct ClassifyStats {
  int64_t inter_groups = 0;       // primitives classified (first level)
  int64_t inactive_prims = 0;     // primitives whose box meets no other: far labels, no ray
  int64_t intra_groups = 0;       // flood-fill groups (second level)
  int64_t rays = 0;               // rays shot
  int64_t explicit_rays = 0;      // of them from an origin with double coordinates
  int64_t ray_retries = 0;        // directions rejected (ray through an edge or vertex)
  int64_t faces_trimmed_early = 0;  // non-intersected faces dropped by their group's label
  // general path: groups lying on a face of a lower primitive (decided without a ray)
  int64_t covered_groups = 0;
  int64_t killed_groups = 0;  // general path: in cells killed for the face's primitive, no ray
  int64_t mixed_groups = 0;   // general path: may hold a dropped piece (carry no labels)
  // general path: groups labelled from a neighbour across a simple piece (no ray)
  int64_t carried_groups = 0;
};

}  // namespace ncsg
