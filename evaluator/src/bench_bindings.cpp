// Micro-benchmark entry points: evaluator._ncsg_bench (benchmarks/, `make microbench`).
// Each function runs one kernel of ncsg in a loop on given data and returns its own timing and
// counters, so Python overhead is not measured.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <chrono>

#include "bind_inputs.hpp"
#include "bvh.hpp"
#include "csg_tree.hpp"
#include "mesh.hpp"
#include "octree.hpp"
#include "predicates.hpp"
#include "trim.hpp"
#include "tritri.hpp"
#include "validate.hpp"

namespace nb = nanobind;
using namespace nb::literals;

using ncsg_bind::FArr;
using ncsg_bind::OpArr;
using ncsg_bind::VArr;
using QArr = nb::ndarray<const double, nb::shape<-1, 4, 3>, nb::c_contig, nb::device::cpu>;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// orient3d on n quadruples of points, `rounds` times: ns per call, the share the static
// filter decided, the sum of signs (so the loop is not optimised away)
nb::dict orient3d_batch(const QArr& q, int rounds) {
  const double* p = q.data();
  size_t n = q.shape(0);
  auto& pc = ncsg::predicate_counters();
  uint64_t ex0 = pc.orient3d_exact.load();
  long sum = 0;
  double t0 = now();
  for (int r = 0; r < rounds; ++r)
    for (size_t i = 0; i < n; ++i) sum += ncsg::orient3d(p + 12 * i, p + 12 * i + 3, p + 12 * i + 6, p + 12 * i + 9);
  double t = now() - t0;
  uint64_t ex = pc.orient3d_exact.load() - ex0;
  nb::dict d;
  double calls = static_cast<double>(n) * rounds;
  d["ns_per_call"] = calls > 0 ? 1e9 * t / calls : 0.0;
  d["filter_success"] = calls > 0 ? 1.0 - static_cast<double>(ex) / calls : 1.0;
  d["sign_sum"] = sum;
  return d;
}

struct Scene {
  ncsg::Soup soup;
  std::vector<ncsg::Bvh> bvhs;
  ncsg::CsgTree tree;
  std::vector<int32_t> nb_begin, nb_list;
  std::vector<uint8_t> active;
};

void load(const std::vector<VArr>& Vs, const std::vector<FArr>& Fs, const OpArr& ops, Scene& s) {
  std::vector<ncsg::PrimInput> prims = ncsg_bind::prim_inputs(Vs, Fs);
  std::vector<std::pair<int32_t, int64_t>> prog(ops.shape(0));
  for (size_t i = 0; i < prog.size(); ++i) prog[i] = {static_cast<int32_t>(ops(i, 0)), ops(i, 1)};
  ncsg::build_soup(prims, s.soup, 1);
  ncsg::build_bvhs(s.soup, s.bvhs, 1);
  s.tree.build(prog, s.soup.n_prims, s.soup.inside_out);
  ncsg::primitive_overlaps(s.soup, s.nb_begin, s.nb_list, s.active);
}

// The broad phase (BVH pairs + trimming) and the exact triangle-triangle tests on its pairs,
// single-threaded: seconds per input triangle, pairs per second.
nb::dict scene_kernels(const std::vector<VArr>& Vs, const std::vector<FArr>& Fs, const OpArr& ops,
                       bool trim) {
  Scene s;
  load(Vs, Fs, ops, s);
  std::vector<uint8_t> dead;
  ncsg::TrimStats st;
  int64_t box_pairs = 0;
  double trim_s = 0;
  double t0 = now();
  auto pairs = ncsg::trimmed_box_pairs(s.soup, s.tree, s.bvhs, s.nb_begin, s.nb_list, dead, st,
                                       box_pairs, trim, 1, trim_s);
  double t_pairs = now() - t0;
  t0 = now();
  int64_t hits = 0;
  for (auto& pr : pairs) hits += ncsg::tri_tri_csg(s.soup, pr.first, pr.second).kind == ncsg::TTKind::Segment;
  double t_tt = now() - t0;
  nb::dict d;
  d["triangles"] = s.soup.n_tris();
  d["pairs"] = static_cast<int64_t>(pairs.size());
  d["dead_triangles"] = st.dead_triangles;
  d["intersecting_pairs"] = hits;
  d["broad_phase_s"] = t_pairs;
  d["trim_s"] = trim_s;
  d["ns_per_triangle_broad_phase"] = 1e9 * t_pairs / std::max(1, s.soup.n_tris());
  d["tritri_s"] = t_tt;
  d["tritri_per_s"] = t_tt > 0 ? pairs.size() / t_tt : 0.0;
  return d;
}
}  // namespace

NB_MODULE(_ncsg_bench, m) {
  m.doc() = "ncsg micro-benchmark kernels (benchmarks/)";
  m.def("orient3d_batch", &orient3d_batch, "quads"_a, "rounds"_a = 1);
  m.def("scene_kernels", &scene_kernels, "V"_a, "F"_a, "ops"_a, "trim"_a = true);
}
