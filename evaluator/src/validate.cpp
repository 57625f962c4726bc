#include "validate.hpp"

#include <algorithm>
#include <atomic>
#include <sstream>

#include "parallel.hpp"
#include "predicates.hpp"
#include "tritri.hpp"

namespace ncsg {

void build_bvhs(const Soup& soup, std::vector<Bvh>& bvhs, int threads) {
  bvhs.assign(soup.n_prims, Bvh());
  parallel_for(soup.n_prims, threads, [&](int64_t p) {
    bvhs[p].build(soup.tri_box, soup.prim_tbegin[p], soup.prim_tbegin[p + 1]);
  });
}

namespace {

// Do triangles x and y of the same primitive intersect improperly?
bool bad_pair(const Soup& s, int32_t x, int32_t y) {
  const int32_t* a = s.tv(x);
  const int32_t* b = s.tv(y);
  int shared = 0, ia = -1, ib = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        ++shared;
        ia = i;
        ib = j;
      }
  // exactly coplanar (certified by the plane classes): straight to the 2D tests
  bool coplanar = s.plane_id[x] == s.plane_id[y];
  int k = coplanar ? dominant_axis(s.vp(a[0]), s.vp(a[1]), s.vp(a[2])) : 0;
  if (shared == 0) {
    if (coplanar)
      return tri_tri_intersect_coplanar(k, s.vp(a[0]), s.vp(a[1]), s.vp(a[2]), s.vp(b[0]),
                                        s.vp(b[1]), s.vp(b[2]));
    return tri_tri_intersect_closed(s.vp(a[0]), s.vp(a[1]), s.vp(a[2]), s.vp(b[0]), s.vp(b[1]),
                                    s.vp(b[2]));
  }
  if (shared == 1) {
    // a = (v, a1, a2), b = (v, b1, b2): improper iff edge a1a2 meets b or edge b1b2 meets a
    const double* v = s.vp(a[ia]);
    const double *a1 = s.vp(a[(ia + 1) % 3]), *a2 = s.vp(a[(ia + 2) % 3]);
    const double *b1 = s.vp(b[(ib + 1) % 3]), *b2 = s.vp(b[(ib + 2) % 3]);
    if (coplanar)
      return seg_tri_intersect_coplanar(k, a1, a2, v, b1, b2) ||
             seg_tri_intersect_coplanar(k, b1, b2, v, a1, a2);
    return seg_tri_intersect_closed(a1, a2, v, b1, b2) || seg_tri_intersect_closed(b1, b2, v, a1, a2);
  }
  if (shared == 2) {
    int wa = -1, wb = -1;
    for (int i = 0; i < 3; ++i) {
      if (a[i] != b[0] && a[i] != b[1] && a[i] != b[2]) wa = a[i];
      if (b[i] != a[0] && b[i] != a[1] && b[i] != a[2]) wb = b[i];
    }
    int u = -1, v = -1;
    for (int i = 0; i < 3; ++i)
      if (a[i] != wa) (u < 0 ? u : v) = a[i];
    if (coplanar) return shared_edge_fold_coplanar(k, s.vp(u), s.vp(v), s.vp(wa), s.vp(wb));
    return shared_edge_fold(s.vp(u), s.vp(v), s.vp(wa), s.vp(wb));
  }
  return true;  // the same triangle twice
}

}  // namespace

void check_self_intersections(const Soup& soup, const std::vector<Bvh>& bvhs, int threads) {
  parallel_for(soup.n_prims, threads, [&](int64_t p) {
    int32_t fx = -1, fy = -1;
    bvhs[p].self_pairs(soup.tri_box, [&](int32_t x, int32_t y) {
      if (fx >= 0) return;
      if (bad_pair(soup, x, y)) {
        fx = x;
        fy = y;
      }
    });
    if (fx >= 0) {
      int32_t ox = soup.tri_orig[fx], oy = soup.tri_orig[fy];
      std::ostringstream s;
      s << soup.who(static_cast<int>(p)) << ": self-intersecting (faces " << std::min(ox, oy)
        << " and " << std::max(ox, oy) << " intersect)";
      throw InputError(s.str());
    }
  });
}

}  // namespace ncsg
