// Face classification (Sheng §6.1, §6.2.2): two-level grouping and label propagation.
//
// First level: per primitive P. A primitive whose bounding box meets no other primitive's has
// every label "far" (no ray, one group). Otherwise the second level: the atoms of P (its
// non-intersected faces and the sub-triangles of its intersected faces) are grouped by a
// breadth-first flood fill across edges that are not intersection segments. A group's labels
// are the sorted set of primitives whose mesh encloses it. The first group of every connected
// part gets its labels by exact ray shooting; a group entered across a segment of primitive Q
// gets its neighbour's labels with Q toggled (Sheng's Proposition 2). Every group's decision
// (see Decision) is computed once from its labels by the sparse membership evaluation.
#pragma once

#include <vector>

#include "bvh.hpp"
#include "csg_tree.hpp"
#include "implicit_point.hpp"
#include "intersect.hpp"
#include "mesh.hpp"
#include "pipeline.hpp"

namespace ncsg {

struct ClassifyInput {
  const Soup* soup;
  const PointTable* pts;
  const CsgTree* tree;
  const std::vector<Bvh>* bvhs;
  const std::vector<uint8_t>* prim_active;
  const std::vector<int32_t>* nb_begin;   // CSR: primitives whose boxes meet each primitive's
  const std::vector<int32_t>* nb_list;
  const std::vector<int32_t>* tess_of;    // per triangle: index into tess, or -1
  const std::vector<FaceTess>* tess;
  const std::vector<uint8_t>* dead;       // per triangle: discarded whole (trim.hpp), not flooded
  // general path, per primitive: classified by its own winding number (it self-intersects)
  const std::vector<uint8_t>* winding = nullptr;
  // general path, per face edge 3t + k: a piece of another surface lies along it (a label may
  // change across it); null: every face edge of an intersected face is a barrier
  const std::vector<uint8_t>* edge_barrier = nullptr;
  // general path, CSR per triangle t: triangles of primitives before t's that are exactly
  // coplanar with t, not dead, and met t in the pair tests (the faces that may coincide with
  // a part of t); null: none are known (every group shoots its ray)
  const std::vector<int32_t>* lower_coplanar_begin = nullptr;
  const std::vector<int32_t>* lower_coplanar_list = nullptr;
  // ordinary path: the live boxes of trimming (KillGrid::pair_needed); faces whose pairs were
  // not tested have primitives of unknown label beyond their live box (classify.cpp)
  const KillGrid* kills = nullptr;
  // general path, per triangle: its plane class (general.cpp): triangles of one class are
  // exactly coplanar (a certificate without predicates; different classes may still be);
  // null: none known
  const std::vector<int32_t>* plane_class = nullptr;
  // general path, per primitive and side (2p: in front, 2p + 1: behind its faces): the nodes
  // its membership there fixes (CsgTree::fixed_nodes; general.cpp drops the pieces only the
  // primitives under them cross, classify makes their labels canonical); null: none
  const std::vector<std::vector<int32_t>>* fixed_nodes = nullptr;
  // general path, per FaceTess: boxes of the pieces dropped from its face as killed by the
  // grid (general.hpp): a group with an atom whose box meets one may hold points of different
  // labels (all of one decision), so it carries none; null: none dropped
  const std::vector<std::vector<Box>>* dropped_boxes = nullptr;
  const std::vector<uint8_t>* dropped_faces = nullptr;  // per triangle: it lost a piece so
  // general path: the grid's killed cells (general.hpp) and, per triangle, whether they
  // decide its points (a face of a clean primitive in no coplanar contact); null: none
  const KillGrid* killed_cells = nullptr;
  const std::vector<uint8_t>* grid_faces = nullptr;
};

struct ClassifyOutput {
  std::vector<int8_t> face_decision;               // per triangle (non-intersected ones)
  std::vector<std::vector<int8_t>> sub_decision;   // per FaceTess, per sub-triangle
};

void classify(const ClassifyInput& in, ClassifyOutput& out, ClassifyStats& stats, int threads);
// The general path (general.cpp; see PrimClassifier::run_general): no label propagation
// across segments or face edges of intersected faces, coplanar faces labelled by orientation.
void classify_general(const ClassifyInput& in, ClassifyOutput& out, ClassifyStats& stats,
                      int threads);

}  // namespace ncsg
