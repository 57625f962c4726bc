// nanobind module `baselines._cgal`: the CGAL Nef and corefinement evaluators.
//
//   nef_evaluate(prims, program) -> dict
//   corefine_evaluate(prims, program) -> dict
//   cgal_version() -> str
//
// Arguments and result as in binding.h; phases are check_s, to_nef_s or convert_in_s,
// boolean_s, convert_out_s. A failure of CGAL raises RuntimeError. The GIL is released
// while CGAL runs.
#include <CGAL/version.h>

#include "binding.h"

using namespace csgbench_cgal;

namespace {

using EvaluateFn = MeshOut (*)(const std::vector<MeshIn>&, const std::vector<Op>&);

nb::dict run(EvaluateFn fn, nb::handle prims, nb::handle program) {
  return run_program(fn, prims, program, "CGAL");
}

}  // namespace

NB_MODULE(_cgal, m) {
  m.doc() = "CGAL baselines of csgbench: Nef polyhedra and corefinement (Epeck kernel)";
  m.attr("OP_PUSH") = static_cast<std::int64_t>(OP_PUSH);
  m.attr("OP_UNION") = static_cast<std::int64_t>(OP_UNION);
  m.attr("OP_INTERSECTION") = static_cast<std::int64_t>(OP_INTERSECTION);
  m.attr("OP_DIFFERENCE") = static_cast<std::int64_t>(OP_DIFFERENCE);
  m.attr("OP_COMPLEMENT") = static_cast<std::int64_t>(OP_COMPLEMENT);

  m.def("cgal_version", []() { return std::string(CGAL_VERSION_STR); },
        "The CGAL version the module was compiled against.");
  m.def(
      "nef_evaluate",
      [](nb::handle prims, nb::handle program) { return run(&nef_evaluate, prims, program); },
      nb::arg("prims"), nb::arg("program"),
      "Evaluate a postfix CSG program with Nef_polyhedron_3<Epeck> (regularized operations, "
      "native complement).");
  m.def(
      "corefine_evaluate",
      [](nb::handle prims, nb::handle program) {
        return run(&corefine_evaluate, prims, program);
      },
      nb::arg("prims"), nb::arg("program"),
      "Evaluate a postfix CSG program by pairwise corefinement of Surface_mesh<Epeck> meshes "
      "(no complements).");
}
