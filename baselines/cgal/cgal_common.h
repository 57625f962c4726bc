// Shared declarations of the CGAL baselines (the nanobind module `baselines._cgal`; the
// program, array checks and rounding, program.cpp, are shared with `baselines._kigumi`).
//
// The Python side flattens a CSG tree into a postfix program (baselines/_cgal_program.py):
// a list of primitives (V #V by 3 float64, F #F by 3 int64) and a list of ops (opcode, arg).
// Each evaluator validates the primitives, converts them to CGAL structures, runs the program
// and converts the result back to an indexed triangle mesh of doubles. Nothing here touches
// Python: the module (module.cpp) copies the arrays' pointers, releases the GIL and calls in.
//
// Errors: a defective primitive or a malformed program throws std::invalid_argument (Python
// ValueError) whose message starts with "primitive <i>: " or "program: "; a failure of the
// library throws std::runtime_error (Python RuntimeError).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

namespace csgbench_cgal {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;

// Opcodes of the postfix program; keep in sync with baselines/_cgal_program.py.
enum Opcode : std::int64_t {
  OP_PUSH = 0,          // push primitive `arg`
  OP_UNION = 1,         // replace the `arg` top entries by their union
  OP_INTERSECTION = 2,  // ... by their intersection
  OP_DIFFERENCE = 3,    // ... by the first (deepest) minus all the others
  OP_COMPLEMENT = 4,    // replace the top entry by its complement (arg unused)
};

struct Op {
  std::int64_t code;
  std::int64_t arg;
};

// A primitive as handed over from Python (borrowed arrays, row-major).
struct MeshIn {
  const double* V;
  std::size_t nv;
  const std::int64_t* F;
  std::size_t nf;
};

// The result: an indexed triangle mesh of doubles, the unbounded flag, timings and counters.
struct MeshOut {
  std::vector<double> V;        // 3 per vertex
  std::vector<std::int64_t> F;  // 3 per triangle
  bool unbounded = false;
  std::map<std::string, double> phases;     // seconds
  std::map<std::string, std::int64_t> counters;
};

class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  // Seconds since the start or the previous lap.
  double lap() {
    auto t = std::chrono::steady_clock::now();
    double s = std::chrono::duration<double>(t - t0_).count();
    t0_ = t;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

// Checks the stack discipline of `ops` against `n_prims` primitives (throws
// std::invalid_argument "program: ..."). Complements are refused unless allowed.
void validate_program(const std::vector<Op>& ops, std::size_t n_prims, bool allow_complement,
                      const char* evaluator);

// Throws std::invalid_argument "primitive <index>: <defect>[, <what>]".
[[noreturn]] void bad_primitive(std::size_t index, const std::string& defect, const char* what);

// The checks every evaluator needs before reading a primitive: vertex indices in range and
// finite coordinates (throws via bad_primitive).
void check_arrays(std::size_t index, const MeshIn& in, const char* what);

// Builds a Surface_mesh from primitive `index` after the combinatorial checks (index range,
// repeated indices, boundary / non-manifold / inconsistently oriented edges, non-manifold
// vertices). `what` ends the messages, e.g. "cannot build a Nef polyhedron".
// Unreferenced vertices are dropped.
Mesh build_mesh(std::size_t index, const MeshIn& in, const char* what);

// The geometric checks: degenerate (zero-area) triangles, self-intersections, and that the
// mesh bounds a volume (outward oriented, shells properly nested).
void check_mesh_geometry(std::size_t index, const Mesh& mesh, const char* what);

// The correctly rounded (nearest, ties to even) double of an exact coordinate.
double round_to_double(const Kernel::FT& x, std::int64_t* n_exact);

// Appends `p` rounded to doubles to out.V.
void push_point(MeshOut& out, const Point& p, std::int64_t* n_exact);

MeshOut nef_evaluate(const std::vector<MeshIn>& prims, const std::vector<Op>& ops);
MeshOut corefine_evaluate(const std::vector<MeshIn>& prims, const std::vector<Op>& ops);

}  // namespace csgbench_cgal
