// CSG-tree trimming before the intersection work (Sheng §6.1, CSGlist / Fig. 9), per triangle.
//
// For a triangle t of primitive P and another primitive Q such that t's closed box meets no
// box of a triangle of Q (no candidate pair with Q: the octree's pairs are exactly the
// overlapping boxes), all of t lies on one side of Q's surface. Its label with respect to Q is
// found for whole components of such triangles at once: P's triangles that meet no Q box and
// share an edge have the same label, so one exact point-in-Q test (ray parity from an input
// vertex, exact orient3d only) or a triangle outside Q's box labels a component. When that
// label fixes a node of the CSG tree above every leaf of P (CsgTree::forced_ancestor), the
// membership does not depend on P anywhere on t: t is *dead* (every part of it is discarded).
//
// A candidate pair of two dead triangles is dropped: its segment would only be tessellated to
// be discarded. Dead triangles are not tessellated and the flood fill never enters them, so the
// labels w.r.t. primitives whose segments were dropped are not tracked there (Sheng's trimmed
// trees); every live triangle keeps all its segments (a pair with one live triangle is kept),
// so the labels propagated over live triangles stay exact. No epsilon: boxes only filter.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "bvh.hpp"
#include "cell_trim.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"

namespace ncsg {

// Whether the double point v, on no triangle of Q (bvh: Q's BVH), is enclosed by Q: its
// winding number w.r.t. Q, counted along a ray, is >= 1 (< 0 for an inside-out Q) -- for a
// clean Q the parity of the crossings; the label CsgTree::forced_ancestor takes.
int ray_enclosed(const Soup& soup, const Bvh& bvh, const double* v, double reach, double slack);
// The ray length (well past every primitive) and the BVH slack for ray_enclosed.
void ray_scale(const Soup& soup, double& reach, double& slack);

struct TrimStats {
  int64_t dead_triangles = 0;
  int64_t trimmed_pairs = 0;
  int64_t label_rays = 0;
  int64_t killer_pairs = 0;  // (P, Q) pairs examined
  int64_t relevance_dead = 0;  // dead: strictly outside the primitive's relevance box
  CellTrimStats cell;        // the finer trimming per grid cell (cell_trim.hpp)
};

// dead: per triangle (output); pairs: sorted candidate pairs, filtered in place. Dead
// triangles per grid cell (cell_trim.hpp) when cell_trimming, else (or where no grid fits)
// per triangle. kills (optional): the grid's killed cells, kept (KillGrid; empty without a grid).
void trim_candidate_pairs(const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
                          const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list,
                          std::vector<std::pair<int32_t, int32_t>>& pairs,
                          std::vector<uint8_t>& dead, TrimStats& stats, int threads,
                          bool cell_trimming = true, KillGrid* kills = nullptr);

// The same without the octree: the overlapping triangle boxes of every pair of primitives by a
// dual traversal of their BVHs (exactly the octree's candidate pairs), the dead triangles
// marked first so pairs of two dead triangles are never listed. Sorted; box_pairs counts all;
// trim_seconds: the time spent marking the dead triangles, per grid cell (cell_trim.hpp) when
// cell_trimming, else (or where no grid fits) per triangle; kills as above. dead_known: `dead`
// already holds the marks of an earlier call on the same input (the general path's pairs,
// all those of a live triangle, after the ordinary path's narrowed ones): only the pairs are
// listed, and stats is left as it is.
std::vector<std::pair<int32_t, int32_t>> trimmed_box_pairs(
    const Soup& soup, const CsgTree& tree, const std::vector<Bvh>& bvhs,
    const std::vector<int32_t>& nb_begin, const std::vector<int32_t>& nb_list,
    std::vector<uint8_t>& dead, TrimStats& stats, int64_t& box_pairs, bool trim, int threads,
    double& trim_seconds, bool cell_trimming = true, KillGrid* kills = nullptr,
    bool dead_known = false);

// Exposed faces (the general path's trimming; CAD: a cutter flush with what it cuts). A face t
// of a clean primitive P (not inside-out, not flagged in `winding`) is exposed when every other
// primitive whose box meets t's box lies in the closed half-space behind t's plane (exact
// orient3d of the box's corners). Near t in front of it every primitive then has its far label
// (P too: it is outside there); behind it P encloses. Where P enclosing fixes the tree's root
// (CsgTree::fixed_nodes) to the value it has with every primitive far, the membership is the
// same on both sides of all of t, whatever the others' labels behind it: t separates nothing,
// so every part of it is discarded, like a dead triangle's. Marks such faces in `dead`
// (live ones only; dead faces are kept); returns how many it marked.
int64_t mark_exposed_faces(const Soup& soup, const CsgTree& tree, const std::vector<int32_t>& nb_begin,
                           const std::vector<int32_t>& nb_list, const std::vector<uint8_t>* winding,
                           std::vector<uint8_t>& dead, int threads);

}  // namespace ncsg
