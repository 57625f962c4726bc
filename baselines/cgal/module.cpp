// nanobind module `baselines._cgal`: the CGAL Nef and corefinement evaluators.
//
//   nef_evaluate(prims, program) -> dict
//   corefine_evaluate(prims, program) -> dict
//   cgal_version() -> str
//
// prims: a sequence of (V, F) pairs, V a C-contiguous #V by 3 float64 array and F a #F by 3
// int64 array; program: a sequence of (opcode, arg) pairs in postfix order (OP_* constants,
// see baselines/_cgal_program.py). The dict has V (#V by 3 float64), F (#F by 3 int64),
// unbounded (bool), phases (seconds measured in C++: check_s, to_nef_s or convert_in_s,
// boolean_s, convert_out_s) and counters (ints).
//
// A defective primitive or program raises ValueError ("primitive <i>: <defect>, ..."), a
// failure of CGAL RuntimeError. The GIL is released while CGAL runs.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <CGAL/version.h>

#include <new>
#include <sstream>
#include <stdexcept>

#include "cgal_common.h"

namespace nb = nanobind;
using namespace csgbench_cgal;

namespace {

using VArray = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using FArray = nb::ndarray<const std::int64_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;

template <class T>
nb::object to_numpy(std::vector<T>&& data) {
  auto* heap = new std::vector<T>(std::move(data));
  heap->reserve(3);  // a non-null pointer even for an empty mesh
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T, nb::shape<-1, 3>>(heap->data(), {heap->size() / 3, 3}, owner)
      .cast();
}

using EvaluateFn = MeshOut (*)(const std::vector<MeshIn>&, const std::vector<Op>&);

nb::dict run(EvaluateFn fn, nb::handle prims_obj, nb::handle program_obj) {
  // Arguments: keep the (possibly converted) arrays alive while CGAL reads them.
  nb::sequence prims_seq = nb::borrow<nb::sequence>(prims_obj);
  const std::size_t n = nb::len(prims_seq);
  std::vector<VArray> vs(n);
  std::vector<FArray> fs(n);
  std::vector<MeshIn> prims(n);
  for (std::size_t i = 0; i < n; ++i) {
    nb::object item = prims_seq[i];
    if (!nb::isinstance<nb::sequence>(item) || nb::len(item) != 2) {
      std::ostringstream s;
      s << "primitive " << i << ": expected a (V, F) pair";
      throw std::invalid_argument(s.str());
    }
    nb::object v_obj = item[0], f_obj = item[1];
    if (!nb::try_cast(v_obj, vs[i])) {
      std::ostringstream s;
      s << "primitive " << i << ": V must be a #V by 3 array of float64 coordinates";
      throw std::invalid_argument(s.str());
    }
    // Indices: int64 as is, other integer types converted; never floats (they would be
    // truncated silently).
    bool f_ok = nb::try_cast(f_obj, fs[i], /*convert=*/false);
    if (!f_ok) {
      nb::ndarray<nb::ro> any;
      if (nb::try_cast(f_obj, any, false)) {
        const auto code = any.dtype().code;
        if (code == static_cast<std::uint8_t>(nb::dlpack::dtype_code::Int) ||
            code == static_cast<std::uint8_t>(nb::dlpack::dtype_code::UInt))
          f_ok = nb::try_cast(f_obj, fs[i], /*convert=*/true);
      }
    }
    if (!f_ok) {
      std::ostringstream s;
      s << "primitive " << i << ": F must be a #F by 3 array of integer indices";
      throw std::invalid_argument(s.str());
    }
    prims[i] = MeshIn{vs[i].data(), vs[i].shape(0), fs[i].data(), fs[i].shape(0)};
  }
  nb::sequence prog_seq = nb::borrow<nb::sequence>(program_obj);
  const std::size_t m = nb::len(prog_seq);
  std::vector<Op> ops(m);
  for (std::size_t i = 0; i < m; ++i) {
    nb::object item = prog_seq[i];
    bool ok = nb::isinstance<nb::sequence>(item) && nb::len(item) == 2;
    if (ok) {
      nb::object code = item[0], arg = item[1];
      ok = nb::try_cast(code, ops[i].code) && nb::try_cast(arg, ops[i].arg);
    }
    if (!ok) {
      std::ostringstream s;
      s << "program: op " << i << ": expected an (opcode, arg) pair of ints";
      throw std::invalid_argument(s.str());
    }
  }

  MeshOut out;
  {
    nb::gil_scoped_release release;
    try {
      out = fn(prims, ops);
    } catch (const std::invalid_argument&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::runtime_error&) {
      throw;
    } catch (const std::exception& e) {  // CGAL's own failures (precondition, assertion, ...)
      throw std::runtime_error(std::string("CGAL failure: ") + e.what());
    }
  }

  nb::dict result;
  result["V"] = to_numpy(std::move(out.V));
  result["F"] = to_numpy(std::move(out.F));
  result["unbounded"] = nb::bool_(out.unbounded);
  nb::dict phases, counters;
  for (const auto& kv : out.phases) phases[kv.first.c_str()] = nb::float_(kv.second);
  for (const auto& kv : out.counters) counters[kv.first.c_str()] = nb::int_(kv.second);
  result["phases"] = phases;
  result["counters"] = counters;
  return result;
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
