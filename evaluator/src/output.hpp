// The output (Sheng §6.2, with an exact twist): for each intersected face, only the pieces of
// intersection segments where the decision changes ("essential" pieces -- the others belong
// to pseudo-intersections, Sheng Fig. 12) are kept as edges; if the first tessellation has
// non-essential pieces, the face is triangulated again with the essential ones only, so the
// output is topologically simple. The points kept on a face edge are the union of what the
// two faces on that edge need, so the output has no T-junctions. Then all kept triangles are
// written with their vertices merged by point identity (exactly equal points are one vertex)
// and rounded to doubles, once.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "classify.hpp"
#include "implicit_point.hpp"
#include "mesh.hpp"
#include "pipeline.hpp"

namespace ncsg {

struct OutputStats {
  int64_t out_triangles = 0;
  int64_t out_vertices = 0;
  int64_t retessellated_faces = 0;   // intersected faces triangulated again (pass B)
  int64_t essential_pieces = 0;      // segment pieces that are edges of the output
  int64_t pseudo_pieces = 0;         // segment pieces dropped (pseudo-intersections)
};

// Output vertices in order of first use: point ids -> indices into V (rounded once).
class VertexWriter {
 public:
  VertexWriter(const PointTable& pts, std::vector<double>& V, std::vector<int64_t>& F)
      : pts_(pts), V_(V), F_(F), vmap_(pts.size(), -1) {
    V.clear();
    F.clear();
  }
  int64_t vid(int32_t p) {
    if (vmap_[p] < 0) {
      vmap_[p] = static_cast<int32_t>(V_.size() / 3);
      double a[3];
      pts_.approx(p, a);
      V_.insert(V_.end(), a, a + 3);
    }
    return vmap_[p];
  }
  void tri(int32_t a, int32_t b, int32_t c) {
    F_.push_back(vid(a));
    F_.push_back(vid(b));
    F_.push_back(vid(c));
  }

 private:
  const PointTable& pts_;
  std::vector<double>& V_;
  std::vector<int64_t>& F_;
  std::vector<int32_t> vmap_;
};

// Steps 1-3 (essential pieces, needed points, second tessellation where pseudo pieces are
// left): the output triangles of every tessellated face (point ids, oriented).
void prune_faces(const Soup& soup, const PointTable& pts, const std::vector<int32_t>& tess_of,
                 const std::vector<FaceTess>& tess, const ClassifyOutput& cls,
                 std::vector<std::vector<std::array<int32_t, 3>>>& tris, OutputStats& stats,
                 int threads, const CollinearTest* collinear = nullptr);

void assemble_output(const Soup& soup, const PointTable& pts, const std::vector<int32_t>& tess_of,
                     const std::vector<FaceTess>& tess, const ClassifyOutput& cls,
                     std::vector<double>& V, std::vector<int64_t>& F, OutputStats& stats,
                     int threads);

}  // namespace ncsg
