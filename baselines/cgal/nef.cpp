// The CGAL Nef polyhedra evaluator: Nef_polyhedron_3 over the Epeck kernel, regularized
// Boolean operations and a native complement.
#include "cgal_common.h"

#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Projection_traits_3.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>

namespace PMP = CGAL::Polygon_mesh_processing;

namespace csgbench_cgal {

namespace {

using Nef = CGAL::Nef_polyhedron_3<Kernel>;
constexpr const char* kWhat = "cannot build a Nef polyhedron";

// The Nef polyhedron of a validated primitive (closed, bounds a volume). The Nef constructor
// from a polygon mesh marks every bounded volume, which ignores orientation: right for
// meshes whose shells all face outward (they cannot be nested, since the mesh bounds a
// volume). A mesh with an inward shell (a cavity) is the symmetric difference of its shells'
// solids, regularized.
Nef primitive_to_nef(Mesh& mesh, std::int64_t* n_shells) {
  auto ccmap = mesh.add_property_map<Mesh::Face_index, std::size_t>("f:csgbench_cc", 0).first;
  const std::size_t ncc = PMP::connected_components(mesh, ccmap);
  mesh.remove_property_map(ccmap);
  *n_shells += static_cast<std::int64_t>(ncc);
  if (ncc <= 1) return Nef(mesh);
  std::vector<Mesh> parts;
  PMP::split_connected_components(mesh, parts);
  bool all_outward = true;
  for (const Mesh& part : parts) all_outward = all_outward && PMP::is_outward_oriented(part);
  if (all_outward) return Nef(mesh);
  Nef acc;
  for (const Mesh& part : parts) acc = acc.symmetric_difference(Nef(part));
  return acc.regularization();
}

// --- evaluation ------------------------------------------------------------------------------
// A stack entry: the Nef polyhedron and whether its set contains the points far away (the
// outer volume's mark), which follows from the operands' by the operation alone. It is kept
// because with a standard (non-extended) kernel a Boolean operation whose result is all of
// space returns the empty polyhedron (CGAL 5.5: A.join(A.complement()) is_empty()): a result
// without vertices is the empty set or all of space, and the tracked mark tells which.
struct Entry {
  Nef nef;
  bool outer;
};

void settle(Entry& e, std::int64_t* n_fixed) {
  if (e.nef.number_of_vertices() != 0) {
    if (e.nef.volumes_begin()->mark() != e.outer)
      throw std::runtime_error("cgal-nef: the outer volume's mark contradicts the operation "
                               "(inconsistent Nef polyhedron)");
    return;
  }
  if (e.nef.is_space() != e.outer) {
    e.nef = Nef(e.outer ? Nef::COMPLETE : Nef::EMPTY);
    ++*n_fixed;
  }
}

// --- output ----------------------------------------------------------------------------------
// The boundary of a regularized Nef polyhedron as triangles oriented away from the set.
// Every facet separates a marked volume from an unmarked one; its halffacet on the unmarked
// side has a plane normal pointing into that volume (a halffacet's normal points into its
// incident volume), i.e. away from the set. The facet's cycles (outer boundary and holes)
// are triangulated by a constrained Delaunay triangulation in the facet's plane, keeping the
// faces at odd nesting depth.
using Ptraits = CGAL::Projection_traits_3<Kernel>;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::size_t, Ptraits>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<int, Ptraits>;
using Fb = CGAL::Constrained_triangulation_face_base_2<Ptraits, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Ptraits, Tds, CGAL::Exact_predicates_tag>;

class BoundaryWriter {
 public:
  explicit BoundaryWriter(MeshOut& out) : out_(out) {}

  void write(const Nef& nef) {
    for (auto h = nef.halffacets_begin(); h != nef.halffacets_end(); ++h) {
      const bool here = h->incident_volume()->mark();
      const bool there = h->twin()->incident_volume()->mark();
      if (here || !there) {
        if (here == there) ++n_skipped_;  // same mark on both sides: not a boundary facet
        continue;
      }
      facet(h);
    }
    out_.counters["exact_roundings"] = n_exact_;
    out_.counters["facets_triangulated"] = n_cdt_;
    if (n_skipped_) out_.counters["facets_not_on_boundary"] = n_skipped_ / 2;
  }

 private:
  std::size_t index_of(Nef::Vertex_const_handle v) {
    auto ins = index_.emplace(&*v, index_.size());
    if (ins.second) push_point(out_, v->point(), &n_exact_);
    return ins.first->second;
  }

  void facet(Nef::Halffacet_const_handle h) {
    cycles_.clear();
    for (auto fc = h->facet_cycles_begin(); fc != h->facet_cycles_end(); ++fc) {
      if (!fc.is_shalfedge()) continue;  // an isolated loop: not in a regularized polyhedron
      cycles_.emplace_back();
      Nef::SHalfedge_const_handle se(fc);
      Nef::SHalfedge_around_facet_const_circulator c(se), end(c);
      CGAL_For_all(c, end) cycles_.back().push_back(c->source()->center_vertex());
    }
    if (cycles_.size() == 1 && cycles_[0].size() == 3) {  // already a triangle, in order
      for (const auto& v : cycles_[0]) out_.F.push_back(static_cast<std::int64_t>(index_of(v)));
      return;
    }
    ++n_cdt_;
    const Kernel::Vector_3 normal = h->plane().orthogonal_vector();
    Cdt cdt{Ptraits(normal)};
    for (const auto& cycle : cycles_) {
      std::vector<Cdt::Vertex_handle> vh;
      vh.reserve(cycle.size());
      for (const auto& v : cycle) {
        vh.push_back(cdt.insert(v->point()));
        vh.back()->info() = index_of(v);
      }
      for (std::size_t i = 0; i < vh.size(); ++i)
        if (vh[i] != vh[(i + 1) % vh.size()]) cdt.insert_constraint(vh[i], vh[(i + 1) % vh.size()]);
    }
    mark_nesting(cdt);
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
      if (f->info() % 2 != 1) continue;
      const Point& p0 = f->vertex(0)->point();
      const Point& p1 = f->vertex(1)->point();
      const Point& p2 = f->vertex(2)->point();
      const bool along = CGAL::cross_product(p1 - p0, p2 - p0) * normal > 0;
      const std::size_t a = f->vertex(0)->info(), b = f->vertex(1)->info(), c = f->vertex(2)->info();
      out_.F.push_back(static_cast<std::int64_t>(a));
      out_.F.push_back(static_cast<std::int64_t>(along ? b : c));
      out_.F.push_back(static_cast<std::int64_t>(along ? c : b));
    }
  }

  // Nesting depth of every face: 0 outside all cycles, +1 across each constrained edge.
  static void mark_nesting(Cdt& cdt) {
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info() = -1;
    std::vector<std::pair<Cdt::Face_handle, int>> seeds{{cdt.infinite_face(), 0}};
    std::vector<Cdt::Face_handle> todo;
    while (!seeds.empty()) {
      auto [start, depth] = seeds.back();
      seeds.pop_back();
      if (start->info() != -1) continue;
      start->info() = depth;
      todo.push_back(start);
      while (!todo.empty()) {
        Cdt::Face_handle f = todo.back();
        todo.pop_back();
        for (int i = 0; i < 3; ++i) {
          Cdt::Face_handle n = f->neighbor(i);
          if (n->info() != -1) continue;
          if (cdt.is_constrained(Cdt::Edge(f, i))) {
            seeds.emplace_back(n, depth + 1);
          } else {
            n->info() = depth;
            todo.push_back(n);
          }
        }
      }
    }
  }

  MeshOut& out_;
  std::unordered_map<const void*, std::size_t> index_;
  std::vector<std::vector<Nef::Vertex_const_handle>> cycles_;
  std::int64_t n_exact_ = 0, n_cdt_ = 0, n_skipped_ = 0;
};

}  // namespace

MeshOut nef_evaluate(const std::vector<MeshIn>& prims, const std::vector<Op>& ops) {
  validate_program(ops, prims.size(), /*allow_complement=*/true, "cgal-nef");
  MeshOut out;
  double check_s = 0, to_nef_s = 0;
  std::int64_t n_shells = 0;

  // Primitives: halfedge mesh (conversion), checks, Nef polyhedron (conversion).
  std::vector<Nef> nefs;
  nefs.reserve(prims.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    Stopwatch sw;
    Mesh mesh = build_mesh(i, prims[i], kWhat);
    to_nef_s += sw.lap();
    check_mesh_geometry(i, mesh, kWhat);
    check_s += sw.lap();
    nefs.push_back(primitive_to_nef(mesh, &n_shells));
    to_nef_s += sw.lap();
  }

  // Evaluation: regularized operations. A union of regular closed sets is regular closed, so
  // only intersections, differences and complements are regularized (once per n-ary node:
  // the regularization of the pointwise n-ary result equals the fold of regularized pairs).
  Stopwatch sw;
  std::int64_t n_ops = 0, n_regularizations = 0, n_fixed = 0;
  std::vector<Entry> stack;
  for (const Op& op : ops) {
    if (op.code == OP_PUSH) {
      stack.push_back(Entry{nefs[static_cast<std::size_t>(op.arg)], false});
      continue;
    }
    if (op.code == OP_COMPLEMENT) {
      // The complement of a regular closed set is open; its closure is the regularization.
      Entry& e = stack.back();
      e.nef = e.nef.complement().closure();
      e.outer = !e.outer;
      settle(e, &n_fixed);
      ++n_ops;
      ++n_regularizations;
      continue;
    }
    const std::size_t k = static_cast<std::size_t>(op.arg);
    const std::size_t base = stack.size() - k;
    Entry acc = stack[base];
    for (std::size_t j = base + 1; j < stack.size(); ++j) {
      const Entry& rhs = stack[j];
      switch (op.code) {
        case OP_UNION:
          acc.nef = acc.nef.join(rhs.nef);
          acc.outer = acc.outer || rhs.outer;
          break;
        case OP_INTERSECTION:
          acc.nef = acc.nef.intersection(rhs.nef);
          acc.outer = acc.outer && rhs.outer;
          break;
        case OP_DIFFERENCE:
          acc.nef = acc.nef.difference(rhs.nef);
          acc.outer = acc.outer && !rhs.outer;
          break;
      }
      settle(acc, &n_fixed);
      ++n_ops;
    }
    if (k > 1 && op.code != OP_UNION) {
      acc.nef = acc.nef.regularization();
      settle(acc, &n_fixed);
      ++n_regularizations;
    }
    stack.resize(base);
    stack.push_back(std::move(acc));
  }
  Entry result = std::move(stack.back());
  stack.clear();
  nefs.clear();
  const double boolean_s = sw.lap();

  // Output: the boundary as triangles, oriented away from the set; when the set contains the
  // outer volume it is unbounded and the faces bound its (bounded) complement.
  out.unbounded = result.outer;
  out.counters["output_2manifold"] = result.nef.is_simple() ? 1 : 0;
  out.counters["nef_vertices"] = static_cast<std::int64_t>(result.nef.number_of_vertices());
  out.counters["nef_facets"] = static_cast<std::int64_t>(result.nef.number_of_facets());
  out.counters["nef_volumes"] = static_cast<std::int64_t>(result.nef.number_of_volumes());
  BoundaryWriter(out).write(result.nef);
  const double convert_out_s = sw.lap();

  out.phases["check_s"] = check_s;
  out.phases["to_nef_s"] = to_nef_s;
  out.phases["boolean_s"] = boolean_s;
  out.phases["convert_out_s"] = convert_out_s;
  out.counters["binary_ops"] = n_ops;
  out.counters["regularizations"] = n_regularizations;
  out.counters["input_shells"] = n_shells;
  if (n_fixed) out.counters["space_empty_fixes"] = n_fixed;
  return out;
}

}  // namespace csgbench_cgal
