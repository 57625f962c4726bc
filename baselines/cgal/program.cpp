// What every exact evaluator of the postfix program shares (the CGAL module and kigumi's):
// the program's stack check, the primitives' array checks, and the rounding of exact
// coordinates to doubles. Light on purpose: no Polygon_mesh_processing, so kigumi's module
// (C++20, its own Boost) compiles it quickly too.
#include "cgal_common.h"

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace csgbench_cgal {

namespace {

[[noreturn]] void bad_program(std::size_t at, const std::string& defect) {
  std::ostringstream s;
  s << "program: op " << at << ": " << defect;
  throw std::invalid_argument(s.str());
}

}  // namespace

void bad_primitive(std::size_t index, const std::string& defect, const char* what) {
  std::ostringstream s;
  s << "primitive " << index << ": " << defect;
  if (what && *what) s << ", " << what;
  throw std::invalid_argument(s.str());
}

void check_arrays(std::size_t index, const MeshIn& in, const char* what) {
  const std::int64_t nv = static_cast<std::int64_t>(in.nv);
  for (std::size_t f = 0; f < in.nf; ++f) {
    const std::int64_t* t = in.F + 3 * f;
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) {
        std::ostringstream s;
        s << "face " << f << " has vertex index " << t[k] << " out of range 0.." << nv - 1;
        bad_primitive(index, s.str(), what);
      }
    }
  }
  for (std::size_t i = 0; i < 3 * in.nv; ++i) {
    if (!std::isfinite(in.V[i])) {
      std::ostringstream s;
      s << "vertex " << i / 3 << " has a non-finite coordinate (" << in.V[i] << ")";
      bad_primitive(index, s.str(), what);
    }
  }
}

void validate_program(const std::vector<Op>& ops, std::size_t n_prims, bool allow_complement,
                      const char* evaluator) {
  std::int64_t depth = 0;
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const Op& op = ops[i];
    switch (op.code) {
      case OP_PUSH:
        if (op.arg < 0 || static_cast<std::size_t>(op.arg) >= n_prims) {
          std::ostringstream s;
          s << "push of primitive " << op.arg << " but there are " << n_prims << " primitives";
          bad_program(i, s.str());
        }
        ++depth;
        break;
      case OP_UNION:
      case OP_INTERSECTION:
      case OP_DIFFERENCE:
        if (op.arg < 1) bad_program(i, "an n-ary operation needs at least one operand");
        if (op.arg > depth) bad_program(i, "stack underflow");
        depth -= op.arg - 1;
        break;
      case OP_COMPLEMENT:
        if (!allow_complement) {
          std::ostringstream s;
          s << evaluator << " does not support complements";
          bad_program(i, s.str());
        }
        if (depth < 1) bad_program(i, "stack underflow");
        break;
      default: {
        std::ostringstream s;
        s << "unknown opcode " << op.code;
        bad_program(i, s.str());
      }
    }
  }
  if (depth != 1) {
    std::ostringstream s;
    s << "program: leaves " << depth << " entries on the stack instead of one";
    throw std::invalid_argument(s.str());
  }
}

namespace {

bool mantissa_is_even(double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  return (bits & 1u) == 0;
}

}  // namespace

double round_to_double(const Kernel::FT& x, std::int64_t* n_exact) {
  // The interval kept by the lazy number is often a single double (an input coordinate).
  const std::pair<double, double> approx = CGAL::to_interval(x);
  if (approx.first == approx.second) return approx.first;
  // Otherwise decide on the exact value: its tightest enclosing doubles, then the nearer one.
  const auto& e = CGAL::exact(x);
  using ET = std::decay_t<decltype(e)>;
  if (n_exact) ++*n_exact;
  const std::pair<double, double> iv = CGAL::to_interval(e);
  if (iv.first == iv.second) return iv.first;
  if (!std::isfinite(iv.first) || !std::isfinite(iv.second))
    return std::isfinite(iv.first) ? iv.second : iv.first;
  const ET mid = (ET(iv.first) + ET(iv.second)) / ET(2);
  switch (CGAL::compare(e, mid)) {
    case CGAL::SMALLER: return iv.first;
    case CGAL::LARGER: return iv.second;
    default: return mantissa_is_even(iv.first) ? iv.first : iv.second;
  }
}

void push_point(MeshOut& out, const Point& p, std::int64_t* n_exact) {
  out.V.push_back(round_to_double(p.x(), n_exact));
  out.V.push_back(round_to_double(p.y(), n_exact));
  out.V.push_back(round_to_double(p.z(), n_exact));
}

}  // namespace csgbench_cgal
