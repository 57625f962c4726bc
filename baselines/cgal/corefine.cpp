// The CGAL corefinement evaluator: Surface_mesh over the Epeck kernel and
// Polygon_mesh_processing::corefine_and_compute_{union,intersection,difference}, pair by pair
// (n-ary nodes folded from the left). Complements are not supported.
#include "cgal_common.h"

#include <sstream>
#include <stdexcept>

#include <CGAL/Polygon_mesh_processing/corefinement.h>

namespace PMP = CGAL::Polygon_mesh_processing;

namespace csgbench_cgal {

namespace {

constexpr const char* kWhat = "cannot be corefined";

const char* op_name(std::int64_t code) {
  switch (code) {
    case OP_UNION: return "union";
    case OP_INTERSECTION: return "intersection";
    default: return "difference";
  }
}

// acc <- acc (op) rhs. Both operands are modified by the corefinement (their faces are split
// along the intersection), so they are working copies.
void apply(std::int64_t code, Mesh& acc, Mesh& rhs, std::int64_t* n_calls) {
  // The empty set needs no corefinement (and is not a valid corefinement input).
  if (acc.is_empty() || rhs.is_empty()) {
    switch (code) {
      case OP_UNION: if (acc.is_empty()) acc = std::move(rhs); break;
      case OP_INTERSECTION: acc.clear(); break;
      default: break;  // difference: acc - {} = acc; {} - rhs = {}
    }
    return;
  }
  Mesh result;
  bool ok = false;
  ++*n_calls;
  switch (code) {
    case OP_UNION: ok = PMP::corefine_and_compute_union(acc, rhs, result); break;
    case OP_INTERSECTION: ok = PMP::corefine_and_compute_intersection(acc, rhs, result); break;
    default: ok = PMP::corefine_and_compute_difference(acc, rhs, result); break;
  }
  if (!ok) {
    std::ostringstream s;
    s << "cgal-corefine: the " << op_name(code)
      << " would not be a 2-manifold surface (corefine_and_compute_" << op_name(code)
      << " returned false)";
    throw std::runtime_error(s.str());
  }
  acc = std::move(result);
}

}  // namespace

MeshOut corefine_evaluate(const std::vector<MeshIn>& prims, const std::vector<Op>& ops) {
  validate_program(ops, prims.size(), /*allow_complement=*/false, "cgal-corefine");
  MeshOut out;
  double check_s = 0, convert_in_s = 0;

  std::vector<Mesh> meshes;
  meshes.reserve(prims.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    Stopwatch sw;
    meshes.push_back(build_mesh(i, prims[i], kWhat));
    convert_in_s += sw.lap();
    check_mesh_geometry(i, meshes.back(), kWhat);
    check_s += sw.lap();
  }

  Stopwatch sw;
  std::int64_t n_calls = 0;
  std::vector<Mesh> stack;
  for (const Op& op : ops) {
    if (op.code == OP_PUSH) {
      stack.push_back(meshes[static_cast<std::size_t>(op.arg)]);  // a working copy
      continue;
    }
    const std::size_t k = static_cast<std::size_t>(op.arg);
    const std::size_t base = stack.size() - k;
    for (std::size_t j = base + 1; j < stack.size(); ++j)
      apply(op.code, stack[base], stack[j], &n_calls);
    stack.resize(base + 1);
  }
  Mesh result = std::move(stack.back());
  stack.clear();
  meshes.clear();
  const double boolean_s = sw.lap();

  // Output: the triangles of the result, vertices rounded to doubles.
  if (result.has_garbage()) result.collect_garbage();
  std::int64_t n_exact = 0;
  out.V.reserve(3 * result.number_of_vertices());
  for (Mesh::Vertex_index v : result.vertices()) push_point(out, result.point(v), &n_exact);
  out.F.reserve(3 * result.number_of_faces());
  for (Mesh::Face_index f : result.faces()) {
    std::size_t n = 0;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(result.halfedge(f), result)) {
      out.F.push_back(static_cast<std::int64_t>(static_cast<std::size_t>(v)));
      ++n;
    }
    if (n != 3) throw std::runtime_error("cgal-corefine: the result has a face that is not a triangle");
  }
  const double convert_out_s = sw.lap();

  out.phases["check_s"] = check_s;
  out.phases["convert_in_s"] = convert_in_s;
  out.phases["boolean_s"] = boolean_s;
  out.phases["convert_out_s"] = convert_out_s;
  out.counters["corefine_calls"] = n_calls;
  out.counters["exact_roundings"] = n_exact;
  return out;
}

}  // namespace csgbench_cgal
