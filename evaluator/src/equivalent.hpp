// Equivalent and complementary operands (Barki et al. 2015, §6.2), detected exactly and
// cheaply before any intersection work.
//
// Two primitives P, Q have the same surface iff every triangle of each is covered by the
// exactly coplanar triangles of the other. Coverage is decided exactly by areas: the
// coplanar triangles of a (validated, non-self-intersecting) surface have disjoint interiors,
// so t is covered iff sum area(t ∩ q) == area(t), computed in rationals in the projection
// dropping t's dominant axis (areas of coplanar polygons are proportional there). If every
// overlap has the same orientation, Q denotes the same set as P (equivalent); if every
// overlap is opposite, Q denotes P's complement. Triangulations may differ arbitrarily.
// Only pairs with exactly equal bounding boxes are tested, and a test stops at the first
// uncovered triangle, so general inputs pay almost nothing. Before any area: two surfaces
// whose flat patches have the same boundary edges, each on the same plane, are the same
// (2-chains in a plane are fixed by their boundaries), which decides a copy triangulated
// otherwise (a CAD part and its turned twin) with comparisons and orient3d only.
//
// A self-intersecting primitive's coplanar triangles may overlap, so coverage by areas
// proves nothing there: a pair with a self-intersecting primitive is equivalent only when
// both have exactly the same oriented triangles, as a multiset (the same surface, so the
// same winding numbers everywhere), and complementary only when one has exactly the other's
// triangles turned over and the other inside-out flag (winding numbers negated: the solid
// {w >= 1} becomes {w <= 0}, its complement). Another triangulation of a self-intersecting
// surface is not merged: the general path resolves those coincident faces.
#pragma once

#include <cstdint>
#include <vector>

#include "bvh.hpp"
#include "mesh.hpp"
#include "validate.hpp"

namespace ncsg {

struct EquivalentMap {
  // rep[q] = p <= q: q has the same surface as p (rep[q] == q: q is its own representative)
  std::vector<int32_t> rep;
  // flip[q]: q denotes the complement of rep[q]
  std::vector<uint8_t> flip;
  int64_t equivalent = 0, complementary = 0;
  int64_t by_boundary = 0;  // of those, decided by their patch boundaries (no areas computed)
  bool any() const { return equivalent + complementary > 0; }
};

// self_intersecting: per primitive, whether it has self-intersecting triangle pairs (empty:
// none has). Groups of primitives with equal boxes are compared in parallel (the result does
// not depend on threads).
void detect_equivalent(const Soup& soup, const std::vector<Bvh>& bvhs,
                       const std::vector<uint8_t>& self_intersecting, EquivalentMap& m,
                       int threads = 1);

// Rewrite the postfix program and the primitive list for the representatives only.
// keep: the primitives that stay, in order; ops are rewritten in place.
void apply_equivalent(const EquivalentMap& m, std::vector<int32_t>& keep,
                      std::vector<std::pair<int32_t, int64_t>>& ops);

}  // namespace ncsg

namespace ncsg {

// The whole step for the pipeline: detect, and if any primitive is equivalent or
// complementary to an earlier one, rebuild soup and BVHs with the representatives only,
// renumber selfx (the validation's self-intersections, found on the old soup) for the new
// one and write the rewritten program to ops_out. Returns whether anything was merged.
bool merge_equivalent(const std::vector<PrimInput>& prims,
                      const std::vector<std::pair<int32_t, int64_t>>& ops, Soup& soup,
                      std::vector<Bvh>& bvhs, SelfIntersections& selfx, int threads,
                      EquivalentMap& m, std::vector<std::pair<int32_t, int64_t>>& ops_out);

}  // namespace ncsg
