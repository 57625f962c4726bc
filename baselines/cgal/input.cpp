// Validation of the primitives and their conversion to a Surface_mesh. Shared by both CGAL
// evaluators (the program and the rounding are in program.cpp, shared with kigumi).
#include "cgal_common.h"

#include <algorithm>
#include <array>
#include <sstream>
#include <stdexcept>

#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/boost/graph/helpers.h>

namespace PMP = CGAL::Polygon_mesh_processing;

namespace csgbench_cgal {

Mesh build_mesh(std::size_t index, const MeshIn& in, const char* what) {
  if (in.nf == 0) bad_primitive(index, "no faces", what);
  check_arrays(index, in, what);

  // Repeated indices.
  for (std::size_t f = 0; f < in.nf; ++f) {
    const std::int64_t* t = in.F + 3 * f;
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      std::ostringstream s;
      s << "face " << f << " repeats a vertex (" << t[0] << ", " << t[1] << ", " << t[2] << ")";
      bad_primitive(index, s.str(), what);
    }
  }

  // Edges: sort the directed half-edges by their undirected edge, then count per edge.
  {
    std::vector<std::array<std::int64_t, 3>> he;  // lo, hi, 1 if lo->hi
    he.reserve(3 * in.nf);
    for (std::size_t f = 0; f < in.nf; ++f) {
      const std::int64_t* t = in.F + 3 * f;
      for (int k = 0; k < 3; ++k) {
        std::int64_t u = t[k], v = t[(k + 1) % 3];
        if (u < v) he.push_back({u, v, 1});
        else he.push_back({v, u, 0});
      }
    }
    std::sort(he.begin(), he.end());
    std::size_t boundary = 0, nonmanifold = 0, misoriented = 0;
    std::array<std::int64_t, 2> first_boundary{}, first_nonmanifold{}, first_misoriented{};
    for (std::size_t i = 0; i < he.size();) {
      std::size_t j = i;
      std::int64_t fwd = 0;
      while (j < he.size() && he[j][0] == he[i][0] && he[j][1] == he[i][1]) fwd += he[j++][2];
      const std::int64_t n = static_cast<std::int64_t>(j - i);
      const std::array<std::int64_t, 2> e{he[i][0], he[i][1]};
      if (n == 1) {
        if (boundary++ == 0) first_boundary = e;
      } else if (n > 2) {
        if (nonmanifold++ == 0) first_nonmanifold = e;
      } else if (fwd != 1) {
        if (misoriented++ == 0) first_misoriented = e;
      }
      i = j;
    }
    if (boundary || nonmanifold || misoriented) {
      std::ostringstream s;
      s << "not a closed 2-manifold (";
      const char* sep = "";
      if (boundary) {
        s << boundary << " boundary edges, first " << first_boundary[0] << "-"
          << first_boundary[1];
        sep = "; ";
      }
      if (nonmanifold) {
        s << sep << nonmanifold << " edges shared by more than two faces, first "
          << first_nonmanifold[0] << "-" << first_nonmanifold[1];
        sep = "; ";
      }
      if (misoriented) {
        s << sep << misoriented << " edges whose two faces are inconsistently oriented, first "
          << first_misoriented[0] << "-" << first_misoriented[1];
      }
      s << ")";
      bad_primitive(index, s.str(), what);
    }
  }

  // Referenced vertices only, in their original order; coordinates must be finite.
  std::vector<std::int64_t> remap(in.nv, -1);
  for (std::size_t f = 0; f < 3 * in.nf; ++f) remap[in.F[f]] = 0;
  std::vector<Point> points;
  points.reserve(in.nv);
  for (std::size_t v = 0; v < in.nv; ++v) {
    if (remap[v] < 0) continue;
    const double* p = in.V + 3 * v;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      std::ostringstream s;
      s << "vertex " << v << " has a non-finite coordinate";
      bad_primitive(index, s.str(), what);
    }
    remap[v] = static_cast<std::int64_t>(points.size());
    points.emplace_back(p[0], p[1], p[2]);
  }
  std::vector<std::array<std::size_t, 3>> polygons(in.nf);
  for (std::size_t f = 0; f < in.nf; ++f)
    for (int k = 0; k < 3; ++k)
      polygons[f][k] = static_cast<std::size_t>(remap[in.F[3 * f + k]]);

  // Every edge is shared by two consistently oriented faces: what remains is a vertex whose
  // faces form several fans (a non-manifold vertex), which a halfedge structure cannot hold.
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons))
    bad_primitive(index, "not a closed 2-manifold (a vertex is non-manifold: its faces form "
                         "more than one fan)", what);

  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  if (mesh.number_of_faces() != in.nf || !CGAL::is_closed(mesh))
    bad_primitive(index, "not a closed 2-manifold (conversion to a halfedge mesh failed)", what);
  return mesh;
}

void check_mesh_geometry(std::size_t index, const Mesh& mesh, const char* what) {
  for (Mesh::Face_index f : mesh.faces()) {
    if (PMP::is_degenerate_triangle_face(f, mesh)) {
      std::ostringstream s;
      s << "face " << static_cast<std::size_t>(f)
        << " is degenerate (its three vertices are collinear)";
      bad_primitive(index, s.str(), what);
    }
  }
  if (PMP::does_self_intersect(mesh))
    bad_primitive(index, "self-intersecting (two faces intersect)", what);
  // does_bound_a_volume also accepts a mesh whose outermost shells all face inward (an
  // unbounded volume); the outermost shell holds the extreme vertex is_outward_oriented tests.
  if (!PMP::does_bound_a_volume(mesh))
    bad_primitive(index, "does not bound a volume (shells inconsistently oriented or nested)",
                  what);
  if (!PMP::is_outward_oriented(mesh))
    bad_primitive(index, "inside-out (its outer shell faces inward)", what);
}

}  // namespace csgbench_cgal
