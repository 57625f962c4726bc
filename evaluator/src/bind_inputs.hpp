// Shared by the two nanobind modules (_ncsg, _ncsg_bench): the typed array inputs and their
// conversion to the core's PrimInput list (views, no copies).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "ncsg.hpp"

namespace ncsg_bind {

namespace nb = nanobind;

using VArr = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using FArr = nb::ndarray<const int64_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using OpArr = nb::ndarray<const int64_t, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;

// One PrimInput per (V #V by 3, F #F by 3) pair, named names[i] (or "p<i>" without names).
inline std::vector<ncsg::PrimInput> prim_inputs(const std::vector<VArr>& Vs,
                                                const std::vector<FArr>& Fs,
                                                const std::vector<std::string>* names = nullptr) {
  if (Vs.size() != Fs.size() || (names && names->size() != Vs.size()))
    throw std::invalid_argument("evaluate: V, F and names must have the same length");
  std::vector<ncsg::PrimInput> prims(Vs.size());
  for (size_t i = 0; i < Vs.size(); ++i) {
    prims[i].V = Vs[i].data();
    prims[i].nv = static_cast<int64_t>(Vs[i].shape(0));
    prims[i].F = Fs[i].data();
    prims[i].nf = static_cast<int64_t>(Fs[i].shape(0));
    prims[i].name = names ? (*names)[i] : "p" + std::to_string(i);
  }
  return prims;
}

}  // namespace ncsg_bind
