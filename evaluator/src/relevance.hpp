// Where each primitive can matter, from bounding boxes and the tree alone (Sheng §6.1's
// trimming with boxes instead of labels).
//
// Every node of the CSG tree has a box holding its set: a primitive's box (everything for an
// inside-out primitive, whose set is unbounded), the hull of a union's operands, the common
// part of an intersection's, a difference's first operand's, everything for a complement.
// Going down from the root: outside the box of a sibling under an intersection (or outside the
// first operand of a difference, for a subtracted operand) that node is false whatever the
// operand is, so the operand cannot change the membership there. A primitive's *relevance
// box* R_P is the hull, over its leaves, of the common part of those boxes along the path to
// the root: at every point outside the closed box R_P (an open set) the membership function
// does not depend on P's label. So no part of P's surface outside R_P can be output and no
// intersection curve on P there bounds the result (a pseudo-intersection, Sheng §6.2.1).
//
// Exact: boxes of input doubles, compared exactly; no rounding is involved.
#pragma once

#include <vector>

#include "csg_tree.hpp"
#include "mesh.hpp"

namespace ncsg {

// A box holding all of space (infinite bounds).
Box all_space();
// The common part of two closed boxes (Box::empty() when they do not meet).
Box box_meet(const Box& a, const Box& b);
// Whether box b lies strictly outside the closed box r (some coordinate range of b is
// strictly beyond r's): then every point of b has a neighbourhood outside r.
inline bool strictly_outside(const Box& b, const Box& r) { return !b.overlaps(r); }

// Per primitive: its relevance box (Box::empty() for a primitive the tree does not use).
std::vector<Box> relevance_boxes(const Soup& soup, const CsgTree& tree);

// Marks dead (trim.hpp: no part of it can be output) every triangle whose box lies strictly
// outside its primitive's relevance box; returns how many were live before.
int64_t mark_dead_outside_relevance(const Soup& soup, const std::vector<Box>& rel,
                                    std::vector<uint8_t>& dead);

}  // namespace ncsg
