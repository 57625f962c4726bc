// Python bindings: evaluator._ncsg.evaluate(...) -> dict.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind_inputs.hpp"
#include "ncsg.hpp"
#include "validate.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using ncsg_bind::FArr;
using ncsg_bind::OpArr;
using ncsg_bind::VArr;

template <class T>
static nb::ndarray<nb::numpy, T, nb::shape<-1, 3>> to_numpy(std::vector<T>&& v) {
  auto* heap = new std::vector<T>(std::move(v));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  size_t rows = heap->size() / 3;
  return nb::ndarray<nb::numpy, T, nb::shape<-1, 3>>(heap->data(), {rows, 3}, owner);
}

static nb::dict evaluate(const std::vector<VArr>& Vs, const std::vector<FArr>& Fs,
                         const std::vector<std::string>& names, const OpArr& ops, bool validate,
                         int threads, bool trim, bool octree, bool cell_trim, bool strict,
                         bool convex_kill) {
  std::vector<ncsg::PrimInput> prims = ncsg_bind::prim_inputs(Vs, Fs, &names);
  std::vector<std::pair<int32_t, int64_t>> prog(ops.shape(0));
  for (size_t i = 0; i < prog.size(); ++i) {
    int64_t op = ops(i, 0);
    if (op < 0 || op > 4) throw std::invalid_argument("evaluate: bad operation code");
    prog[i] = {static_cast<int32_t>(op), ops(i, 1)};
  }
  ncsg::EvalOptions opt;
  opt.validate = validate;
  opt.threads = threads;
  opt.trim = trim;
  opt.octree = octree;
  opt.cell_trim = cell_trim;
  opt.strict = strict;
  opt.convex_kill = convex_kill;
  ncsg::EvalResult R;
  {
    nb::gil_scoped_release release;
    R = ncsg::evaluate(prims, prog, opt);
  }
  nb::dict d;
  d["V"] = to_numpy(std::move(R.V));
  d["F"] = to_numpy(std::move(R.F));
  d["unbounded"] = R.unbounded;
  d["threads"] = R.threads;
  d["general_reason"] = R.general_reason;
  nb::dict phases, counters;
  for (auto& [k, v] : R.phases) phases[k.c_str()] = v;
  for (auto& [k, v] : R.counters) counters[k.c_str()] = v;
  d["phases"] = phases;
  d["counters"] = counters;
  return d;
}

// ncsg's input checks alone (the harness's exact self-intersection test): raises ValueError
// naming the first defective primitive, as evaluate would before any work.
static void validate_input(const std::vector<VArr>& Vs, const std::vector<FArr>& Fs,
                           const std::vector<std::string>& names, int threads) {
  std::vector<ncsg::PrimInput> prims = ncsg_bind::prim_inputs(Vs, Fs, &names);
  nb::gil_scoped_release release;
  ncsg::Soup soup;
  ncsg::build_soup(prims, soup, threads);
  std::vector<ncsg::Bvh> bvhs;
  ncsg::build_bvhs(soup, bvhs, threads);
  ncsg::check_self_intersections(soup, bvhs, threads);
}

NB_MODULE(_ncsg, m) {
  m.doc() = "ncsg: exact non-incremental CSG evaluation of triangle meshes (Sheng et al. 2018)";
  m.def("evaluate", &evaluate, "V"_a, "F"_a, "names"_a, "ops"_a, "validate"_a = true,
        "threads"_a = 0, "trim"_a = true, "octree"_a = false, "cell_trim"_a = true,
        "strict"_a = false, "convex_kill"_a = true,
        "Evaluate a CSG tree. V, F: lists of (#V,3) float64 and (#F,3) int64 arrays; names: "
        "primitive names; ops: (#ops,2) int64 postfix program (op, arg) with op 0 = push "
        "primitive arg, 1 = union of arg operands, 2 = intersection of arg, 3 = difference of "
        "arg (first minus the rest), 4 = complement. strict: refuse self-intersecting primitives "
        "(else each denotes the set where its winding number reaches 1, or 0 if inside-out). "
        "convex_kill: the general path drops pieces lying strictly inside or outside a convex "
        "operand that fixes the tree (work only, the same result). Returns a dict with V, F, unbounded, "
        "threads, phases, counters.");
  m.def("validate", &validate_input, "V"_a, "F"_a, "names"_a, "threads"_a = 0,
        "ncsg's input checks alone (closed, oriented, non-zero volume, exact "
        "self-intersection test); raises ValueError naming the primitive and the defect.");
  m.def("version", []() { return std::string(ncsg::version_string()); });
}
