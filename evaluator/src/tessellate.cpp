#include "tessellate.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <string>

namespace ncsg {

namespace {

class Cdt {
 public:
  struct Tri {
    int32_t v[3];
    int32_t nb[3];
    int32_t tag[3];
    bool dead = false;
  };

  Cdt(const PointTable& pts, int axis, bool permissive = false)
      : pts_(&pts), axis_(axis), permissive_(permissive) {}

  // Start a new face, keeping the buffers' capacity (one Cdt per thread serves every face:
  // per-face allocations were a tenth of the tessellation's instructions).
  void reset(const PointTable& pts, int axis, bool permissive, int32_t face,
             const CollinearTest* collinear) {
    pts_ = &pts;
    axis_ = axis;
    face_ = face;
    collinear_ = collinear;
    permissive_ = permissive;
    sign_ = 1;
    tris_.clear();
    pid_.clear();
    lines_.clear();
    cur_lines_ = no_lines();
    star_a_.clear();
    star_b_.clear();
    vert_tri_.clear();
    uv_.clear();
    ball_.clear();
    legal_stack_.clear();
    sorted_pid_.clear();
    last_ = 0;
    rng_ = 12345;
  }

  void init(const int32_t c[3]) {
    for (int k = 0; k < 3; ++k) {
      PointLines l = no_lines();
      add_line(l, edge_line(k));
      add_line(l, edge_line((k + 2) % 3));
      add_vertex(c[k], l, projected(c[k]));
    }
    sign_ = orient2d_points(*pts_, axis_, c[0], c[1], c[2]);
    if (sign_ == 0) throw InternalError("tessellate: degenerate face projection");
    Tri t;
    for (int k = 0; k < 3; ++k) {
      t.v[k] = k;
      t.nb[k] = -1;
      t.tag[k] = boundary_tag(k);
    }
    tris_.push_back(t);
    vert_tri_.assign(3, 0);
    last_ = 0;
  }

  // Point id pid's rounded coordinates in the projection plane.
  std::array<double, 2> projected(int32_t pid) const {
    double c[3];
    pts_->approx(pid, c);
    return {c[(axis_ + 1) % 3], c[(axis_ + 2) % 3]};
  }

  // Insert point id pid (uv: projected(pid)); returns its local vertex index.
  int32_t insert(int32_t pid, const PointLines& lines, const std::array<double, 2>& uv) {
    int32_t t, where;
    cur_lines_ = lines;
    cur_ball_ = projected_ball(*pts_, axis_, pid);
    int kind = locate(pid, t, where);
    if (kind == 2) {  // coincides with a vertex
      int32_t lv = tris_[t].v[where];
      if (pid_[lv] != pid)
        throw UnsupportedError("degenerate configuration: two distinct intersection points coincide; not supported yet");
      return lv;
    }
    int32_t p = add_vertex(pid, lines, uv);
    if (kind == 0) split_tri(t, p);
    else split_edge(t, where, p);
    legalize(p);
    return p;
  }

  void insert_constraint(int32_t a, int32_t b, int32_t tag) {
    int guard = 0;
    while (a != b) {
      if (++guard > 1000000) throw InternalError("tessellate: constraint insertion does not terminate");
      int32_t next = insert_constraint_step(a, b, tag);
      a = next;
    }
  }

  void output(std::vector<SubTri>& out) const {
    std::vector<int32_t> remap(tris_.size(), -1);
    int32_t n = 0;
    for (size_t i = 0; i < tris_.size(); ++i)
      if (!tris_[i].dead) remap[i] = n++;
    out.clear();
    out.reserve(n);
    for (size_t i = 0; i < tris_.size(); ++i) {
      const Tri& t = tris_[i];
      if (t.dead) continue;
      SubTri s;
      for (int k = 0; k < 3; ++k) {
        s.v[k] = pid_[t.v[k]];
        s.nb[k] = t.nb[k] < 0 ? -1 : remap[t.nb[k]];
        s.tag[k] = t.tag[k];
      }
      out.push_back(s);
    }
  }

  int32_t local_of(int32_t pid) const {
    auto it = std::lower_bound(sorted_pid_.begin(), sorted_pid_.end(), std::make_pair(pid, -1));
    if (it == sorted_pid_.end() || it->first != pid) return -1;
    return it->second;
  }
  void index_pids() {
    sorted_pid_.clear();
    for (int32_t i = 0; i < static_cast<int32_t>(pid_.size()); ++i) sorted_pid_.push_back({pid_[i], i});
    std::sort(sorted_pid_.begin(), sorted_pid_.end());
  }

 private:
  const PointTable* pts_;
  int axis_;
  int32_t face_ = -1;
  const CollinearTest* collinear_ = nullptr;
  bool permissive_ = false;
  int sign_ = 1;
  std::vector<Tri> tris_;
  std::vector<int32_t> pid_;       // local vertex -> point id
  std::vector<PointLines> lines_;  // local vertex -> lines it lies on
  PointLines cur_lines_ = no_lines();
  std::vector<Ball2> ball_;  // local vertex -> projected_ball
  Ball2 cur_ball_{};
  std::vector<int32_t> star_a_;
  mutable std::vector<int32_t> star_b_;
  std::vector<int32_t> vert_tri_;  // local vertex -> a live triangle containing it
  std::vector<std::array<double, 2>> uv_;  // local vertex -> rounded projected coordinates
  std::vector<int32_t> legal_stack_;
  std::vector<std::pair<int32_t, int32_t>> sorted_pid_;
  int32_t last_ = 0;
  uint32_t rng_ = 12345;

  int32_t add_vertex(int32_t pid, const PointLines& lines, const std::array<double, 2>& uv) {
    uv_.push_back(uv);
    ball_.push_back(projected_ball(*pts_, axis_, pid));
    pid_.push_back(pid);
    lines_.push_back(lines);
    vert_tri_.push_back(-1);
    return static_cast<int32_t>(pid_.size()) - 1;
  }

  static bool share_line(const PointLines& a, const PointLines& b, const PointLines& c) {
    for (int32_t x : a) {
      if (x == kNoLine) break;
      bool inb = x == b[0] || x == b[1] || x == b[2] || x == b[3];
      if (inb && (x == c[0] || x == c[1] || x == c[2] || x == c[3])) return true;
    }
    return false;
  }
  // (each first from the local vertices' balls, projected_ball: contiguous here, where the
  // point table's boxes are scattered reads, and most calls are decided by them)
  int orient(int32_t a, int32_t b, int32_t c) const {
    if (share_line(lines_[a], lines_[b], lines_[c])) return 0;
    int s = orient2d_ball_filter(ball_[a], ball_[b], ball_[c]);
    if (s == kUncertain) s = exact_orient(pid_[a], pid_[b], pid_[c]);
    return sign_ * s;
  }
  // The same, or kUncertain where only the exact stage could decide (optional decisions).
  int orient_filtered(int32_t a, int32_t b, int32_t c) const {
    if (share_line(lines_[a], lines_[b], lines_[c])) return 0;
    int s = orient2d_ball_filter(ball_[a], ball_[b], ball_[c]);
    if (s == kUncertain) s = orient2d_points_past_ball(*pts_, axis_, pid_[a], pid_[b], pid_[c]);
    return s == kUncertain ? s : sign_ * s;
  }
  // with the point being inserted (pid, lines in cur_lines_, ball in cur_ball_)
  int orient_pid(int32_t a, int32_t b, int32_t pid) const {
    if (share_line(lines_[a], lines_[b], cur_lines_)) return 0;
    int s = orient2d_ball_filter(ball_[a], ball_[b], cur_ball_);
    if (s == kUncertain) s = exact_orient(pid_[a], pid_[b], pid);
    return sign_ * s;
  }
  // orient2d past the ball filter (run on the Cdt's own balls): the other filters, the
  // caller's collinearity, the exact stage
  int exact_orient(int32_t p, int32_t q, int32_t r) const {
    const int s = orient2d_points_past_ball(*pts_, axis_, p, q, r);
    if (s != kUncertain) return s;
    if (collinear_ && collinear_->collinear(face_, p, q, r)) return 0;
    return orient2d_points_exact(*pts_, axis_, p, q, r);
  }

  void set_tri(int32_t t, int32_t a, int32_t b, int32_t c) {
    Tri& x = tris_[t];
    x.v[0] = a;
    x.v[1] = b;
    x.v[2] = c;
    x.dead = false;
    vert_tri_[a] = vert_tri_[b] = vert_tri_[c] = t;
  }
  void set_edge(int32_t t, int i, int32_t nb, int32_t tag) {
    tris_[t].nb[i] = nb;
    tris_[t].tag[i] = tag;
  }
  // In triangle n, the edge y -> x (opposite of x -> y) now borders triangle t.
  void relink(int32_t n, int32_t x, int32_t y, int32_t t) {
    if (n < 0) return;
    Tri& m = tris_[n];
    for (int k = 0; k < 3; ++k)
      if (m.v[k] == y && m.v[(k + 1) % 3] == x) {
        m.nb[k] = t;
        return;
      }
    throw InternalError("tessellate: broken adjacency");
  }
  int32_t new_tri() {
    tris_.push_back(Tri());
    return static_cast<int32_t>(tris_.size()) - 1;
  }

  // Whether d lies inside the circumcircle of triangle (a, b, c), in rounded coordinates.
  // Only the shape of the triangulation depends on it (Delaunay-like triangles keep the point
  // walks and constraint insertions short), never its validity: every flip is checked by the
  // exact orientations, and the flips per inserted point are bounded.
  bool in_circle_approx(int32_t a, int32_t b, int32_t c, int32_t d) const {
    const double dx = uv_[d][0], dy = uv_[d][1];
    const double ax = uv_[a][0] - dx, ay = uv_[a][1] - dy, bx = uv_[b][0] - dx, by = uv_[b][1] - dy,
                 cx = uv_[c][0] - dx, cy = uv_[c][1] - dy;
    const double det = (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
                       (cx * cx + cy * cy) * (ax * by - bx * ay);
    return sign_ * det > 0;
  }

  // Lawson flips around the new vertex p: the edges opposite p whose far apex lies inside the
  // circumcircle are flipped when the quadrilateral is strictly convex (exact orientations).
  void legalize(int32_t p) {
    auto& st = legal_stack_;
    st.clear();
    star(p, st);
    int budget = 64 + 4 * static_cast<int>(st.size());
    while (!st.empty() && budget > 0) {
      int32_t t = st.back();
      st.pop_back();
      const Tri& x = tris_[t];
      int k = -1;
      for (int j = 0; j < 3; ++j)
        if (x.v[(j + 2) % 3] == p) k = j;  // edge k = v[k] -> v[k+1], opposite p
      if (k < 0 || x.tag[k] != kTagPlain || x.nb[k] < 0) continue;
      int32_t u = x.nb[k], r = x.v[k], l = x.v[(k + 1) % 3], y = -1;
      for (int j = 0; j < 3; ++j)
        if (tris_[u].v[j] != r && tris_[u].v[j] != l) y = tris_[u].v[j];
      if (y < 0 || !in_circle_approx(p, r, l, y)) continue;
      // nearly degenerate quadrilaterals are left alone: their exact test is not worth a flip
      int s1 = orient_filtered(p, y, r), s2 = orient_filtered(p, y, l);
      if (s1 == kUncertain || s2 == kUncertain || s1 * s2 >= 0) continue;  // not strictly convex
      --budget;
      flip(t, k);  // t = (p, r, y), u = (y, l, p)
      st.push_back(t);
      st.push_back(u);
    }
  }

  // 0: strictly inside triangle t; 1: on edge `where` of t; 2: equal to vertex `where` of t.
  int classify_in(int32_t t, int32_t pid, int32_t& where) const {
    const Tri& x = tris_[t];
    int o[3];
    for (int k = 0; k < 3; ++k) {
      o[k] = orient_pid(x.v[k], x.v[(k + 1) % 3], pid);
      if (o[k] < 0) return -1;
    }
    return kind_of_signs(o, where);
  }
  // The point's place in a triangle from its (non-negative) signs against the three edges:
  // 0 inside, 1 on edge `where`, 2 on vertex `where`
  static int kind_of_signs(const int o[3], int32_t& where) {
    int zeros = (o[0] == 0) + (o[1] == 0) + (o[2] == 0);
    if (zeros == 0) return 0;
    if (zeros == 1) {
      for (int k = 0; k < 3; ++k)
        if (o[k] == 0) where = k;
      return 1;
    }
    // two zero edges: the vertex they share
    for (int k = 0; k < 3; ++k)
      if (o[k] != 0) where = (k + 2) % 3;
    return 2;
  }

  int locate(int32_t pid, int32_t& t, int32_t& where) {
    int32_t cur = last_;
    if (cur < 0 || cur >= static_cast<int32_t>(tris_.size()) || tris_[cur].dead) cur = first_live();
    int64_t limit = 4 * static_cast<int64_t>(tris_.size()) + 64;
    // (the edge a step entered through has the point strictly inside: its sign is the
    // opposite of the one that made the step, and is not asked again)
    int entered = -1;
    for (int64_t step = 0; step < limit; ++step) {
      const Tri& x = tris_[cur];
      rng_ = rng_ * 1103515245u + 12345u;
      int start = static_cast<int>((rng_ >> 16) % 3);
      int32_t move = -1;
      int o[3];
      for (int kk = 0; kk < 3; ++kk) {
        int k = (start + kk) % 3;
        o[k] = k == entered ? 1 : orient_pid(x.v[k], x.v[(k + 1) % 3], pid);
        if (o[k] < 0) {
          move = x.nb[k];
          if (move < 0) throw InternalError("tessellate: point outside the face");
          break;
        }
      }
      if (move < 0) {
        t = cur;
        return kind_of_signs(o, where);
      }
      entered = -1;
      for (int j = 0; j < 3; ++j)
        if (tris_[move].nb[j] == cur) entered = j;
      cur = move;
    }
    // fall back to a scan (the walk can cycle in a non-Delaunay triangulation)
    for (int32_t i = 0; i < static_cast<int32_t>(tris_.size()); ++i) {
      if (tris_[i].dead) continue;
      int kind = classify_in(i, pid, where);
      if (kind >= 0) {
        t = i;
        return kind;
      }
    }
    throw InternalError("tessellate: point not found in the face");
  }

  int32_t first_live() const {
    for (int32_t i = 0; i < static_cast<int32_t>(tris_.size()); ++i)
      if (!tris_[i].dead) return i;
    throw InternalError("tessellate: empty triangulation");
  }

  void split_tri(int32_t t, int32_t p) {
    Tri old = tris_[t];
    int32_t a = old.v[0], b = old.v[1], c = old.v[2];
    int32_t t1 = new_tri(), t2 = new_tri();
    set_tri(t, a, b, p);
    set_tri(t1, b, c, p);
    set_tri(t2, c, a, p);
    set_edge(t, 0, old.nb[0], old.tag[0]);
    set_edge(t, 1, t1, kTagPlain);
    set_edge(t, 2, t2, kTagPlain);
    set_edge(t1, 0, old.nb[1], old.tag[1]);
    set_edge(t1, 1, t2, kTagPlain);
    set_edge(t1, 2, t, kTagPlain);
    set_edge(t2, 0, old.nb[2], old.tag[2]);
    set_edge(t2, 1, t, kTagPlain);
    set_edge(t2, 2, t1, kTagPlain);
    relink(old.nb[1], b, c, t1);
    relink(old.nb[2], c, a, t2);
    last_ = t;
  }

  void split_edge(int32_t t, int i, int32_t p) {
    Tri old = tris_[t];
    int32_t a = old.v[i], b = old.v[(i + 1) % 3], c = old.v[(i + 2) % 3];
    int32_t u = old.nb[i], tag = old.tag[i];
    int32_t nbc = old.nb[(i + 1) % 3], tbc = old.tag[(i + 1) % 3];
    int32_t nca = old.nb[(i + 2) % 3], tca = old.tag[(i + 2) % 3];
    int32_t tA = t, tB = new_tri();
    int32_t uA = -1, uB = -1;
    int32_t d = -1, nad = -1, tad = 0, ndb = -1, tdb = 0;
    if (u >= 0) {
      Tri uo = tris_[u];
      int j = -1;
      for (int k = 0; k < 3; ++k)
        if (uo.v[k] == b && uo.v[(k + 1) % 3] == a) j = k;
      if (j < 0) throw InternalError("tessellate: broken adjacency in edge split");
      d = uo.v[(j + 2) % 3];
      nad = uo.nb[(j + 1) % 3];
      tad = uo.tag[(j + 1) % 3];
      ndb = uo.nb[(j + 2) % 3];
      tdb = uo.tag[(j + 2) % 3];
      uA = u;
      uB = new_tri();
    }
    set_tri(tA, a, p, c);
    set_tri(tB, p, b, c);
    set_edge(tA, 0, uA, tag);
    set_edge(tA, 1, tB, kTagPlain);
    set_edge(tA, 2, nca, tca);
    set_edge(tB, 0, uB, tag);
    set_edge(tB, 1, nbc, tbc);
    set_edge(tB, 2, tA, kTagPlain);
    relink(nbc, b, c, tB);
    // nca already points to t == tA
    if (u >= 0) {
      set_tri(uA, p, a, d);
      set_tri(uB, b, p, d);
      set_edge(uA, 0, tA, tag);
      set_edge(uA, 1, nad, tad);
      set_edge(uA, 2, uB, kTagPlain);
      set_edge(uB, 0, tB, tag);
      set_edge(uB, 1, uA, kTagPlain);
      set_edge(uB, 2, ndb, tdb);
      // nad pointed to u == uA already
      relink(ndb, d, b, uB);
    }
    last_ = tA;
  }

  // The triangles around local vertex a.
  void star(int32_t a, std::vector<int32_t>& out) const {
    out.clear();
    int32_t t0 = vert_tri_[a];
    if (t0 < 0 || tris_[t0].dead) throw InternalError("tessellate: vertex without triangle");
    auto pos = [&](int32_t t) {
      for (int k = 0; k < 3; ++k)
        if (tris_[t].v[k] == a) return k;
      throw InternalError("tessellate: broken star");
    };
    int32_t t = t0;
    for (;;) {  // counter-clockwise: across edge (v[i+2] -> a)
      out.push_back(t);
      int i = pos(t);
      int32_t n = tris_[t].nb[(i + 2) % 3];
      if (n < 0) break;
      if (n == t0) return;
      t = n;
      if (out.size() > tris_.size()) throw InternalError("tessellate: star does not close");
    }
    t = t0;
    for (;;) {  // clockwise: across edge (a -> v[i+1])
      int i = pos(t);
      int32_t n = tris_[t].nb[i];
      if (n < 0) break;
      t = n;
      out.push_back(t);
      if (out.size() > tris_.size()) throw InternalError("tessellate: star does not close");
    }
  }

  void mark_edge(int32_t t, int k, int32_t tag) {
    Tri& x = tris_[t];
    int32_t old = x.tag[k];
    if (permissive_ && (is_boundary_tag(old) || old >= 0)) return;
    if (is_boundary_tag(old))
      throw UnsupportedError("degenerate configuration: an intersection segment runs along a face edge; not supported yet");
    if (old >= 0 && old != tag)
      throw UnsupportedError("degenerate configuration: intersection segments of two primitives overlap; not supported yet");
    x.tag[k] = tag;
    int32_t n = x.nb[k];
    if (n < 0) return;
    Tri& y = tris_[n];
    for (int j = 0; j < 3; ++j)
      if (y.v[j] == x.v[(k + 1) % 3] && y.v[(j + 1) % 3] == x.v[k]) {
        y.tag[j] = tag;
        return;
      }
    throw InternalError("tessellate: broken adjacency in mark");
  }

  // One step of inserting constraint a-b: returns the vertex reached (b, or a vertex lying
  // exactly on the segment).
  int32_t insert_constraint_step(int32_t a, int32_t b, int32_t tag) {
    std::vector<int32_t>& st = star_a_;
    star(a, st);
    // existing edge?
    for (int32_t t : st) {
      const Tri& x = tris_[t];
      for (int k = 0; k < 3; ++k) {
        if ((x.v[k] == a && x.v[(k + 1) % 3] == b)) {
          mark_edge(t, k, tag);
          return b;
        }
      }
    }
    for (int32_t t : st) {
      const Tri& x = tris_[t];
      for (int k = 0; k < 3; ++k)
        if (x.v[k] == b && x.v[(k + 1) % 3] == a) {
          mark_edge(t, k, tag);
          return b;
        }
    }
    // the triangle whose wedge at a contains b
    int32_t t0 = -1;
    int ia = -1;
    for (int32_t t : st) {
      const Tri& x = tris_[t];
      int i = 0;
      while (x.v[i] != a) ++i;
      int32_t xv = x.v[(i + 1) % 3], yv = x.v[(i + 2) % 3];
      int o1 = orient(a, xv, b), o2 = orient(a, yv, b);
      if (o1 >= 0 && o2 <= 0) {
        if (o1 == 0) {  // xv lies on the segment a-b
          mark_edge(t, i, tag);
          return xv;
        }
        if (o2 == 0) {
          mark_edge(t, (i + 2) % 3, tag);  // edge yv -> a
          return yv;
        }
        t0 = t;
        ia = i;
        break;
      }
    }
    if (t0 < 0) throw InternalError("tessellate: no triangle towards the constraint");

    // walk along a-b collecting the crossed edges; stop at b or at a vertex on the segment
    std::deque<std::pair<int32_t, int32_t>> crossed;
    int32_t r = tris_[t0].v[(ia + 1) % 3], l = tris_[t0].v[(ia + 2) % 3];
    int32_t cur = t0;
    int32_t end = -1;
    for (int guard = 0;; ++guard) {
      if (guard > static_cast<int>(tris_.size()) + 8) throw InternalError("tessellate: constraint walk does not terminate");
      const Tri& x = tris_[cur];
      int k = -1;
      for (int j = 0; j < 3; ++j)
        if (x.v[j] == r && x.v[(j + 1) % 3] == l) k = j;
      if (k < 0) throw InternalError("tessellate: lost the crossed edge");
      if (x.tag[k] != kTagPlain)
        throw UnsupportedError("degenerate configuration: intersection segments cross without a crossing point (or one runs along a face edge); not supported yet");
      crossed.push_back({r, l});
      int32_t n = x.nb[k];
      if (n < 0) throw InternalError("tessellate: constraint leaves the face");
      const Tri& y = tris_[n];
      int32_t w = -1;
      for (int j = 0; j < 3; ++j)
        if (y.v[j] != r && y.v[j] != l) w = y.v[j];
      cur = n;
      if (w == b) {
        end = b;
        break;
      }
      int o = orient(a, b, w);
      if (o == 0) {
        end = w;
        break;
      }
      if (o > 0) l = w;
      else r = w;
    }
    // Sloan's method: flip crossed edges that are diagonals of strictly convex quadrilaterals
    // until none is left; then a-end is an edge.
    int64_t guard = 0, limit = 64 + 16 * static_cast<int64_t>(crossed.size()) * static_cast<int64_t>(crossed.size());
    while (!crossed.empty()) {
      if (++guard > limit) throw InternalError("tessellate: edge flipping does not terminate");
      auto [er, el] = crossed.front();
      crossed.pop_front();
      int32_t t, k;
      find_edge(er, el, t, k);
      int32_t u = tris_[t].nb[k];
      int32_t x = tris_[t].v[(k + 2) % 3];
      int32_t y = -1;
      for (int j = 0; j < 3; ++j)
        if (tris_[u].v[j] != er && tris_[u].v[j] != el) y = tris_[u].v[j];
      int s1 = orient(x, y, er), s2 = orient(x, y, el);
      if (s1 * s2 >= 0) {  // not strictly convex: try later
        crossed.push_back({er, el});
        continue;
      }
      flip(t, k);
      int o1 = orient(a, end, x), o2 = orient(a, end, y);
      if (o1 * o2 < 0) crossed.push_back({x, y});
    }
    int32_t t, k;
    if (!find_edge_any(a, end, t, k)) throw InternalError("tessellate: constraint missing after flips");
    mark_edge(t, k, tag);
    return end;
  }

  // The triangle t and edge k with directed edge p -> q.
  void find_edge(int32_t p, int32_t q, int32_t& t, int32_t& k) const {
    if (!find_directed(p, q, t, k)) throw InternalError("tessellate: edge not found");
  }
  bool find_directed(int32_t p, int32_t q, int32_t& t, int32_t& k) const {
    std::vector<int32_t>& st = star_b_;
    star(p, st);
    for (int32_t c : st)
      for (int j = 0; j < 3; ++j)
        if (tris_[c].v[j] == p && tris_[c].v[(j + 1) % 3] == q) {
          t = c;
          k = j;
          return true;
        }
    return false;
  }
  bool find_edge_any(int32_t p, int32_t q, int32_t& t, int32_t& k) const {
    return find_directed(p, q, t, k) || find_directed(q, p, t, k);
  }

  // Flip edge k of triangle t (r -> l, apex x) with its neighbour u (l -> r, apex y):
  // the new triangles are (x, r, y) and (y, l, x).
  void flip(int32_t t, int k) {
    Tri T = tris_[t];
    int32_t u = T.nb[k];
    Tri U = tris_[u];
    int32_t r = T.v[k], l = T.v[(k + 1) % 3], x = T.v[(k + 2) % 3];
    int j = -1;
    for (int m = 0; m < 3; ++m)
      if (U.v[m] == l && U.v[(m + 1) % 3] == r) j = m;
    if (j < 0) throw InternalError("tessellate: broken adjacency in flip");
    int32_t y = U.v[(j + 2) % 3];
    int32_t n_lx = T.nb[(k + 1) % 3], g_lx = T.tag[(k + 1) % 3];
    int32_t n_xr = T.nb[(k + 2) % 3], g_xr = T.tag[(k + 2) % 3];
    int32_t n_ry = U.nb[(j + 1) % 3], g_ry = U.tag[(j + 1) % 3];
    int32_t n_yl = U.nb[(j + 2) % 3], g_yl = U.tag[(j + 2) % 3];
    set_tri(t, x, r, y);
    set_edge(t, 0, n_xr, g_xr);
    set_edge(t, 1, n_ry, g_ry);
    set_edge(t, 2, u, kTagPlain);
    set_tri(u, y, l, x);
    set_edge(u, 0, n_yl, g_yl);
    set_edge(u, 1, n_lx, g_lx);
    set_edge(u, 2, t, kTagPlain);
    relink(n_ry, r, y, t);
    relink(n_lx, l, x, u);
    last_ = t;
  }
};

struct FaceScratch {
  Cdt cdt;
  std::vector<std::array<double, 2>> uv;
  std::vector<std::pair<uint64_t, int32_t>> order;
  explicit FaceScratch(const PointTable& p) : cdt(p, 0) {}
};

// This thread's buffers. Not inlined on purpose: in a shared module every access to a
// thread_local object is a __tls_get_addr call, which the compiler recomputes rather than
// keep in a register (600 calls per face); a pointer returned by a call is kept.
__attribute__((noinline)) FaceScratch& face_scratch(const PointTable& pts) {
  thread_local FaceScratch scratch(pts);
  return scratch;
}

}  // namespace

void tessellate_face(const PointTable& pts, const TessInput& in, std::vector<SubTri>& out) {
  // (per-thread buffers, reused by every face this thread tessellates)
  FaceScratch& sc = face_scratch(pts);
  Cdt& cdt = sc.cdt;
  auto& uv = sc.uv;
  auto& order = sc.order;
  cdt.reset(pts, in.axis, in.permissive, in.face, in.collinear);
  cdt.init(in.corner);
  // insertion in Z-order of the rounded projected coordinates: each point is found by a short
  // walk from the previous one (only the speed depends on the order)
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  uv.resize(in.points.size());
  for (size_t i = 0; i < in.points.size(); ++i) {
    uv[i] = cdt.projected(in.points[i]);
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], uv[i][k]);
      hi[k] = std::max(hi[k], uv[i][k]);
    }
  }
  order.clear();
  for (size_t i = 0; i < in.points.size(); ++i) {
    int32_t pid = in.points[i];
    if (pid == in.corner[0] || pid == in.corner[1] || pid == in.corner[2]) continue;
    uint64_t code = 0;
    for (int k = 0; k < 2; ++k) {
      double f = hi[k] > lo[k] ? (uv[i][k] - lo[k]) / (hi[k] - lo[k]) : 0.0;
      uint64_t q = static_cast<uint64_t>(std::clamp(f, 0.0, 1.0) * 2097151.0);
      for (int b = 0; b < 21; ++b) code |= ((q >> b) & 1u) << (2 * b + k);
    }
    order.push_back({code, static_cast<int32_t>(i)});
  }
  std::sort(order.begin(), order.end());
  for (auto& [code, i] : order)
    cdt.insert(in.points[i], static_cast<size_t>(i) < in.lines.size() ? in.lines[i] : no_lines(), uv[i]);
  cdt.index_pids();
  for (const TessInput::Con& c : in.cons) {
    int32_t a = cdt.local_of(c.a), b = cdt.local_of(c.b);
    if (a < 0 || b < 0) throw InternalError("tessellate: constraint endpoint not inserted");
    cdt.insert_constraint(a, b, c.tag);
  }
  cdt.output(out);
}

void subtris_meeting_segment(const PointTable& pts, const std::vector<SubTri>& tris, int32_t a,
                             int32_t b, std::vector<int32_t>& out) {
  Box sb = pts.box_any(a);
  sb.add(pts.box_any(b));
  for (size_t j = 0; j < tris.size(); ++j) {
    const int32_t* v = tris[j].v;
    Box tb = pts.box_any(v[0]);
    tb.add(pts.box_any(v[1]));
    tb.add(pts.box_any(v[2]));
    if (tb.overlaps(sb)) out.push_back(static_cast<int32_t>(j));
  }
}

}  // namespace ncsg
