// The Python side of a postfix-program evaluator module (`baselines._cgal`, `baselines._kigumi`):
// reading the primitives and the program from Python sequences, running the evaluator with the
// GIL released, and the result dict. Header-only so each module compiles it with its own flags.
//
// prims: a sequence of (V, F) pairs, V a C-contiguous #V by 3 float64 array and F a #F by 3
// integer array; program: a sequence of (opcode, arg) pairs in postfix order (OP_* constants,
// see baselines/_cgal_program.py). The dict has V (#V by 3 float64), F (#F by 3 int64),
// unbounded (bool), phases (seconds measured in C++) and counters (ints).
//
// A defective primitive or program raises ValueError ("primitive <i>: <defect>, ..."), a
// failure of the library RuntimeError.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgal_common.h"

namespace csgbench_cgal {

namespace nb = nanobind;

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

// The primitives as borrowed arrays; `vs` and `fs` keep the (possibly converted) arrays alive.
inline std::vector<MeshIn> read_prims(nb::handle prims_obj, std::vector<VArray>& vs,
                                      std::vector<FArray>& fs) {
  nb::sequence prims_seq = nb::borrow<nb::sequence>(prims_obj);
  const std::size_t n = nb::len(prims_seq);
  vs.assign(n, VArray());
  fs.assign(n, FArray());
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
  return prims;
}

inline std::vector<Op> read_program(nb::handle program_obj) {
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
  return ops;
}

inline nb::dict to_dict(MeshOut&& out) {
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

// Reads the arguments, runs `fn(prims, ops)` without the GIL and returns the result dict.
// Exceptions other than invalid_argument, bad_alloc and runtime_error (the library's own
// precondition and assertion failures) become runtime_error "<library> failure: ...".
template <class Fn>
nb::dict run_program(Fn&& fn, nb::handle prims_obj, nb::handle program_obj,
                     const char* library) {
  std::vector<VArray> vs;
  std::vector<FArray> fs;
  const std::vector<MeshIn> prims = read_prims(prims_obj, vs, fs);
  const std::vector<Op> ops = read_program(program_obj);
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
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string(library) + " failure: " + e.what());
    }
  }
  return to_dict(std::move(out));
}

}  // namespace csgbench_cgal
