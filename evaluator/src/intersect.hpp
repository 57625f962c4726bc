// The intersection phase (Sheng §5): exact triangle-triangle tests on the candidate pairs,
// the intersection segments with implicit endpoints (Sheng's cross lists), the per-face
// point lists with coincident points merged by their symbolic keys, and the crossings of
// segments from different primitives inside a face (three-plane points, Sheng Fig. 13).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "cell_trim.hpp"
#include "implicit_point.hpp"
#include "mesh.hpp"

namespace ncsg {

// The intersection of triangle f (primitive P) and triangle g (primitive Q != P): a segment
// between implicit points p[0], p[1]. It lies on both faces.
struct Segment {
  int32_t f, g;
  int32_t p[2];
};

struct Intersections {
  std::vector<Segment> segs;
  // CSR over triangles: the segments lying on each triangle
  std::vector<int32_t> seg_begin, seg_list;
  // CSR over triangles: the crossing points (TPI point ids) inside each triangle
  std::vector<int32_t> cross_begin, cross_list;
  // CSR over triangles: edge-plane points on a triangle's edges that end no segment on it
  // (its pair with that plane's face was not tested, KillGrid::pair_needed; the faces across
  // the edge have them): inserted so that both faces split the edge at the same points
  std::vector<int32_t> edge_begin, edge_list;
  std::vector<int32_t> intersected;  // triangles with a segment or an edge point, ascending
  // per segment: bit 0 set when it is a pseudo-intersection on face f, bit 1 on face g, known
  // before any tessellation (KillGrid: the membership does not depend on that face's
  // primitive anywhere near it); it is then not inserted in that face, nor its crossings
  std::vector<uint8_t> drop;

  bool dropped_on(int32_t seg, int32_t face) const {
    return !drop.empty() && ((drop[seg] >> (segs[seg].f == face ? 0 : 1)) & 1);
  }

  int32_t other_face(int32_t seg, int32_t face) const {
    return segs[seg].f == face ? segs[seg].g : segs[seg].f;
  }
};

struct IntersectStats {
  int64_t candidate_pairs = 0;
  int64_t intersecting_pairs = 0;
  int64_t intersected_faces = 0;
  int64_t crossings = 0;
  int64_t point_contacts = 0;  // non-coplanar pairs meeting in a single point (no segment)
  int64_t edge_contacts = 0;   // non-coplanar pairs touching along an edge (no segment)
  int64_t dropped_segments = 0;  // segment sides known to be pseudo-intersections (drop)
  int64_t edge_points_added = 0;  // edge_list entries
};

void compute_intersections(const Soup& soup, const std::vector<std::pair<int32_t, int32_t>>& pairs,
                           PointTable& pts, Intersections& out, IntersectStats& stats,
                           int threads, const std::vector<uint8_t>* trimmed = nullptr,
                           const std::vector<uint8_t>* winding = nullptr,
                           const KillGrid* kills = nullptr);

}  // namespace ncsg
