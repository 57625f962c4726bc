// nanobind module `baselines._kigumi`: kigumi (the public implementation of Barki et al. 2015)
// running the postfix program of baselines/_cgal_program.py.
//
//   kigumi_evaluate(prims, program, threads) -> dict
//   kigumi_version() -> str
//
// Arguments and result as in ../binding.h. kigumi's Boolean is binary: one
// Boolean_region_builder per pair of regions (it mixes the two boundaries once; any of the 16
// operators is then an extraction). Each n-ary node is folded from the left; a complement is
// the operator F (A^c) of a builder of the region with the empty set, so unbounded regions and
// the universe stay kigumi's own (Region::full()). Primitives go in as triangle soups over
// the Epeck kernel, unchanged: open, non-manifold and inside-out meshes are taken as kigumi
// takes them. What its README says must not occur — degenerate faces and overlapping faces —
// is found with kigumi's own Find_defects and refused (InputRefused, a ValueError naming the
// primitive).
//
// phases: check_s (Find_defects), convert_in_s, boolean_s (builders and extractions),
// convert_out_s. counters: binary_booleans, complements, partial_intersection_warnings,
// exact_coordinates (output coordinates rounded from a non-double exact value), threads.
#include <kigumi/Boolean_operator.h>
#include <kigumi/Boolean_region_builder.h>
#include <kigumi/Find_defects.h>
#include <kigumi/Region.h>
#include <kigumi/Triangle_soup.h>
#include <kigumi/Warnings.h>
#include <kigumi/threading.h>

#include <CGAL/version.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../binding.h"

#ifndef CSGBENCH_KIGUMI_VERSION
#define CSGBENCH_KIGUMI_VERSION "unknown"
#endif

using namespace csgbench_cgal;

namespace {

using Region = kigumi::Region<Kernel>;
using Soup = kigumi::Triangle_soup<Kernel>;
using Builder = kigumi::Boolean_region_builder<Kernel, kigumi::Null_data>;
using kigumi::Boolean_operator;

constexpr const char* kWhat = "kigumi requires none (its README: the result is undefined)";

// A primitive outside kigumi's documented input domain: raised in Python as
// baselines._kigumi.InputRefused (a ValueError), which the evaluator reports as Unsupported
// (refused, Barki's "NO2"), apart from failures.
struct InputRefused : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

[[noreturn]] void refuse(std::size_t index, const std::string& defect) {
  std::ostringstream s;
  s << "primitive " << index << ": " << defect << ", " << kWhat;
  throw InputRefused(s.str());
}

// Primitive `index` as a kigumi region, after kigumi's own defect check.
Region to_region(std::size_t index, const MeshIn& in, double* check_s, double* convert_s) {
  Stopwatch sw;
  check_arrays(index, in, "");
  if (in.nf == 0) return Region::empty();
  Soup soup;
  for (std::size_t v = 0; v < in.nv; ++v)
    soup.add_vertex(Point(in.V[3 * v], in.V[3 * v + 1], in.V[3 * v + 2]));
  for (std::size_t f = 0; f < in.nf; ++f) {
    const std::int64_t* t = in.F + 3 * f;
    soup.add_face({kigumi::Vertex_index{static_cast<std::size_t>(t[0])},
                   kigumi::Vertex_index{static_cast<std::size_t>(t[1])},
                   kigumi::Vertex_index{static_cast<std::size_t>(t[2])}});
  }
  *convert_s += sw.lap();
  kigumi::Find_defects<Kernel, kigumi::Null_data> defects{soup};
  const std::size_t degenerate =
      defects.trivial_degenerate_faces().size() + defects.non_trivial_degenerate_faces().size();
  const std::size_t overlapping = defects.overlapping_faces().size();
  *check_s += sw.lap();
  if (degenerate) {
    std::ostringstream s;
    s << degenerate << " degenerate (zero-area) face" << (degenerate == 1 ? "" : "s");
    refuse(index, s.str());
  }
  if (overlapping) {
    std::ostringstream s;
    s << overlapping << " overlapping face" << (overlapping == 1 ? "" : "s")
      << " (the mesh intersects itself)";
    refuse(index, s.str());
  }
  return Region{std::move(soup)};
}

Boolean_operator binary_operator(std::int64_t code) {
  switch (code) {
    case OP_UNION: return Boolean_operator::UNION;
    case OP_INTERSECTION: return Boolean_operator::INTERSECTION;
    default: return Boolean_operator::DIFFERENCE;
  }
}

struct Counts {
  std::int64_t binary = 0, complements = 0, warnings = 0;
};

Region combine(const Region& a, const Region& b, Boolean_operator op, Counts& n) {
  Builder builder{a, b};
  if (builder.warnings() != kigumi::Warnings::NONE) ++n.warnings;
  return builder(op);
}

// Whether a boundary-defined region contains the points far away: kigumi's own side test
// (exact) at a point outside the boundary's bounding box.
bool is_unbounded(const Region& r) {
  if (r.is_full()) return true;
  if (r.is_empty()) return false;
  const CGAL::Bbox_3 box = r.boundary().bbox();
  const double pad = 1.0 + std::max({box.xmax() - box.xmin(), box.ymax() - box.ymin(),
                                     box.zmax() - box.zmin()});
  const Point far(box.xmax() + pad, box.ymax() + pad, box.zmax() + pad);
  return r.bounded_side(far) == CGAL::ON_BOUNDED_SIDE;
}

MeshOut evaluate(const std::vector<MeshIn>& prims, const std::vector<Op>& ops,
                 std::size_t threads) {
  validate_program(ops, prims.size(), /*allow_complement=*/true, "kigumi");
  kigumi::Threading_options options;
  options.set_num_threads(threads);
  kigumi::Threading_context context{options};

  MeshOut out;
  double check_s = 0, convert_s = 0;
  std::vector<Region> regions;
  regions.reserve(prims.size());
  for (std::size_t i = 0; i < prims.size(); ++i)
    regions.push_back(to_region(i, prims[i], &check_s, &convert_s));
  out.phases["check_s"] = check_s;
  out.phases["convert_in_s"] = convert_s;

  Stopwatch sw;
  Counts n;
  std::vector<Region> stack;
  for (const Op& op : ops) {
    if (op.code == OP_PUSH) {
      stack.push_back(regions[static_cast<std::size_t>(op.arg)]);
    } else if (op.code == OP_COMPLEMENT) {
      stack.back() = combine(stack.back(), Region::empty(), Boolean_operator::F, n);
      ++n.complements;
    } else {
      const std::size_t k = static_cast<std::size_t>(op.arg);
      const std::size_t base = stack.size() - k;
      Region acc = std::move(stack[base]);
      for (std::size_t j = base + 1; j < stack.size(); ++j) {
        acc = combine(acc, stack[j], binary_operator(op.code), n);
        ++n.binary;
      }
      stack.resize(base);
      stack.push_back(std::move(acc));
    }
  }
  const Region& result = stack.back();
  out.unbounded = is_unbounded(result);
  out.phases["boolean_s"] = sw.lap();

  std::int64_t n_exact = 0;
  const Soup& soup = result.boundary();
  if (!result.is_empty_or_full()) {
    out.V.reserve(3 * soup.num_vertices());
    for (auto vi : soup.vertices()) push_point(out, soup.point(vi), &n_exact);
    out.F.reserve(3 * soup.num_faces());
    for (auto fi : soup.faces())
      for (auto vi : soup.face(fi)) out.F.push_back(static_cast<std::int64_t>(vi.idx()));
  }
  out.phases["convert_out_s"] = sw.lap();
  out.counters["binary_booleans"] = n.binary;
  out.counters["complements"] = n.complements;
  out.counters["partial_intersection_warnings"] = n.warnings;
  out.counters["exact_coordinates"] = n_exact;
  out.counters["threads"] = static_cast<std::int64_t>(options.num_threads());
  return out;
}

}  // namespace

NB_MODULE(_kigumi, m) {
  m.doc() = "kigumi (Barki et al. 2015, enhanced) as a csgbench baseline (Epeck kernel)";
  nb::exception<InputRefused>(m, "InputRefused", PyExc_ValueError);
  m.def("kigumi_version",
        []() { return std::string(CSGBENCH_KIGUMI_VERSION) + " (CGAL " CGAL_VERSION_STR ")"; },
        "The kigumi snapshot and the CGAL version the module was compiled against.");
  m.def(
      "kigumi_evaluate",
      [](nb::handle prims, nb::handle program, std::size_t threads) {
        return run_program(
            [threads](const std::vector<MeshIn>& p, const std::vector<Op>& o) {
              return evaluate(p, o, threads);
            },
            prims, program, "kigumi");
      },
      nb::arg("prims"), nb::arg("program"), nb::arg("threads"),
      "Evaluate a postfix CSG program with kigumi's Boolean_region_builder, pair by pair "
      "(complements native), on `threads` threads.");
}
