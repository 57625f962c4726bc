// The input: all primitives' vertices and triangles in flat global arrays (a "soup" with
// per-primitive ranges), edge adjacency within each primitive, bounding boxes.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace ncsg {

// A defect of the input (becomes a Python ValueError).
struct InputError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};
// A configuration ncsg detects but does not handle yet (also a ValueError).
struct UnsupportedError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};
// A broken internal invariant (becomes RuntimeError; a bug to report).
struct InternalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Box {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  static Box empty() {
    Box b;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::numeric_limits<double>::infinity();
      b.hi[k] = -std::numeric_limits<double>::infinity();
    }
    return b;
  }
  void add(const double* p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = p[k] < lo[k] ? p[k] : lo[k];
      hi[k] = p[k] > hi[k] ? p[k] : hi[k];
    }
  }
  void add(const Box& b) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = b.lo[k] < lo[k] ? b.lo[k] : lo[k];
      hi[k] = b.hi[k] > hi[k] ? b.hi[k] : hi[k];
    }
  }
  bool overlaps(const Box& b) const {  // closed boxes
    return lo[0] <= b.hi[0] && b.lo[0] <= hi[0] && lo[1] <= b.hi[1] && b.lo[1] <= hi[1] &&
           lo[2] <= b.hi[2] && b.lo[2] <= hi[2];
  }
  bool contains(const Box& b) const {  // b within this closed box
    return lo[0] <= b.lo[0] && b.hi[0] <= hi[0] && lo[1] <= b.lo[1] && b.hi[1] <= hi[1] &&
           lo[2] <= b.lo[2] && b.hi[2] <= hi[2];
  }
  bool valid() const { return lo[0] <= hi[0]; }
  // How far a ray from o (within the box) in direction d runs inside it (rounded; a
  // heuristic's cost, never a decision)
  double exit_length(const double* o, const double* d) const {
    double t = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k)
      if (d[k] != 0) t = std::min(t, ((d[k] > 0 ? hi[k] : lo[k]) - o[k]) / d[k]);
    return std::max(t, 0.0);
  }
};

struct PrimInput {
  const double* V = nullptr;   // nv x 3, row-major
  int64_t nv = 0;
  const int64_t* F = nullptr;  // nf x 3
  int64_t nf = 0;
  std::string name;
};

struct Soup {
  int n_prims = 0;
  std::vector<double> V;           // 3 per vertex; primitives concatenated
  std::vector<int32_t> T;          // 3 per kept triangle; global vertex ids
  std::vector<int32_t> tri_prim;   // primitive of each triangle
  std::vector<int32_t> tri_orig;   // index of the triangle in its primitive's input F
  std::vector<int32_t> prim_vbegin, prim_tbegin;  // n_prims + 1 each
  std::vector<std::string> names;
  std::vector<uint8_t> inside_out;  // negative signed volume: denotes its outside
  std::vector<Box> prim_box;
  std::vector<Box> tri_box;
  // adj[3*t + i]: across edge i (= T[3t+i] -> T[3t+(i+1)%3]) the neighbouring triangle's
  // 3*t' + i', or -1 if the edge has no partner (only next to a dropped zero-area triangle).
  std::vector<int32_t> adj;
  // fan_next[3*t + i]: the next face edge (3*t' + i') around the edge's radially sorted fan
  // (a cycle through every face on the edge); equals adj on manifold edges. On a non-manifold
  // edge (more than two faces, Barki §7.1) adj pairs each face with the face across the wedge
  // of solid behind it, so adjacency stays an involution and the flood fill is unchanged.
  std::vector<int32_t> fan_next;
  int64_t nonmanifold_edges = 0;
  // plane_id[t]: the smallest triangle id among the triangles edge-connected to t through
  // exactly coplanar neighbours (they share one supporting plane)
  std::vector<int32_t> plane_id;
  int64_t dropped_degenerate = 0;

  int n_tris() const { return static_cast<int>(tri_prim.size()); }
  int n_verts() const { return static_cast<int>(V.size() / 3); }
  const double* vp(int v) const { return &V[3 * static_cast<size_t>(v)]; }
  const int32_t* tv(int t) const { return &T[3 * static_cast<size_t>(t)]; }
  std::string who(int prim) const;  // "primitive 3 'cow'"
};

// Copy the input, check it (non-finite coordinates, indices, closed, oriented, manifold
// edges), drop zero-area triangles, build adjacency, boxes and the inside-out flags.
// Throws InputError naming the primitive and the defect.
void build_soup(const std::vector<PrimInput>& prims, Soup& soup, int threads);

}  // namespace ncsg
