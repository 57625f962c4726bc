#include "ncsg.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bvh.hpp"
#include "classify.hpp"
#include "csg_tree.hpp"
#include "equivalent.hpp"
#include "general.hpp"
#include "implicit_point.hpp"
#include "intersect.hpp"
#include "octree.hpp"
#include "output.hpp"
#include "parallel.hpp"
#include "pipeline.hpp"
#include "predicates.hpp"
#include "tessellate.hpp"
#include "trim.hpp"
#include "validate.hpp"

namespace ncsg {

const char* version_string() { return "ncsg 0.1 (exact; general position)"; }

namespace {

// The process's peak resident set so far (kB; Linux /proc, else 0): memory per phase.
int64_t peak_rss_kb() {
  FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  int64_t kb = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::atoll(line + 6);
  std::fclose(f);
  return kb;
}

class Clock {
 public:
  Clock() : start_(std::chrono::steady_clock::now()), t0_(start_) {}
  double lap() {
    auto t = std::chrono::steady_clock::now();
    double s = std::chrono::duration<double>(t - t0_).count();
    t0_ = t;
    return s;
  }
  double since_start() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_, t0_;
};

void tessellate_intersected(const Soup& soup, const PointTable& pts, const Intersections& isx,
                            const std::vector<uint8_t>& dead,
                            std::vector<int32_t>& tess_of, std::vector<FaceTess>& tess,
                            int threads, const std::vector<uint8_t>* winding) {
  tess_of.assign(soup.n_tris(), -1);
  // dead faces (trim.hpp) are discarded whole: not tessellated
  std::vector<int32_t> faces;
  faces.reserve(isx.intersected.size());
  for (int32_t t : isx.intersected)
    if (!dead[t]) faces.push_back(t);
  tess.assign(faces.size(), FaceTess());
  for (size_t i = 0; i < faces.size(); ++i) tess_of[faces[i]] = static_cast<int32_t>(i);
  parallel_for(static_cast<int64_t>(tess.size()), threads, [&](int64_t fi) {
    int32_t t = faces[fi];
    FaceTess& ft = tess[fi];
    ft.face = t;
    const int32_t* c = soup.tv(t);
    ft.axis = dominant_axis(soup.vp(c[0]), soup.vp(c[1]), soup.vp(c[2]));
    TessInput in;
    in.axis = ft.axis;
    for (int k = 0; k < 3; ++k) in.corner[k] = c[k];
    // points with the lines they lie on: the segment's line F x G, a face edge, or for a
    // crossing point the lines of its two other planes
    std::vector<std::pair<int32_t, int32_t>> pl;
    std::vector<std::array<int32_t, 3>> left_out;  // segments not inserted: ends, primitive
    auto on_edge = [&](int32_t pid) {
      if (pts.is_input(pid)) return -1;
      const PointKey& k = pts.key(pid);
      if (k.kind != static_cast<uint8_t>(PKind::LPI)) return -1;
      for (int e = 0; e < 3; ++e)
        if (k.a == std::min(c[e], c[(e + 1) % 3]) && k.b == std::max(c[e], c[(e + 1) % 3])) return e;
      return -1;
    };
    for (int32_t i = isx.seg_begin[t]; i < isx.seg_begin[t + 1]; ++i) {
      const Segment& s = isx.segs[isx.seg_list[i]];
      int32_t g = s.f == t ? s.g : s.f;
      // a pseudo-intersection known in advance is not inserted; its ends on the face's edges
      // are (the faces across them keep theirs: the edge pieces must match for the flood fill)
      const bool drop = isx.dropped_on(isx.seg_list[i], t);
      for (int32_t p : s.p) {
        // (an end at a corner: a segment of a self-intersecting primitive from a vertex
        // its two faces share; corners are not inserted as points)
        if (p == c[0] || p == c[1] || p == c[2]) continue;
        int e = on_edge(p);
        if (drop && e < 0) continue;
        pl.push_back({p, soup.plane_id[g]});
        if (e >= 0) pl.push_back({p, edge_line(e)});
      }
      if (drop) {
        ft.dropped.push_back(soup.tri_prim[g]);
        left_out.push_back({s.p[0], s.p[1], soup.tri_prim[g]});
        continue;
      }
      // the tag: g's primitive; g itself (after the primitives) for a self-intersecting
      // primitive, whose winding number changes by g's orientation (classify.cpp)
      int32_t q = soup.tri_prim[g];
      in.cons.push_back({s.p[0], s.p[1], winding && (*winding)[q] ? soup.n_prims + g : q});
    }
    // edge points without a segment here (the pair was not tested; Intersections::edge_list)
    for (int32_t i = isx.edge_begin[t]; i < isx.edge_begin[t + 1]; ++i) {
      int32_t p = isx.edge_list[i];
      int e = on_edge(p);
      if (e < 0) throw InternalError("tessellation: an added edge point is not on the face's edges");
      pl.push_back({p, soup.plane_id[pts.key(p).c]});
      pl.push_back({p, edge_line(e)});
    }
    for (int32_t i = isx.cross_begin[t]; i < isx.cross_begin[t + 1]; ++i) {
      int32_t p = isx.cross_list[i];
      const PointKey& k = pts.key(p);
      for (int32_t x : {k.a, k.b, k.c})
        if (x != t) pl.push_back({p, soup.plane_id[x]});
    }
    add_points_with_lines(pl, in);
    std::sort(ft.dropped.begin(), ft.dropped.end());
    ft.dropped.erase(std::unique(ft.dropped.begin(), ft.dropped.end()), ft.dropped.end());
    tessellate_face(pts, in, ft.tris);
    std::vector<int32_t> met;
    for (const auto& lo : left_out) {
      met.clear();
      subtris_meeting_segment(pts, ft.tris, lo[0], lo[1], met);
      for (int32_t j : met) ft.sub_dropped.push_back({j, lo[2]});
    }
    std::sort(ft.sub_dropped.begin(), ft.sub_dropped.end());
    ft.sub_dropped.erase(std::unique(ft.sub_dropped.begin(), ft.sub_dropped.end()), ft.sub_dropped.end());
    ft.pids = std::move(in.points);
    ft.plines = std::move(in.lines);
    ft.index_boundary_pieces();
  }, 4);
}

}  // namespace

EvalResult evaluate(const std::vector<PrimInput>& prims,
                    const std::vector<std::pair<int32_t, int64_t>>& ops, const EvalOptions& opt) {
  EvalResult R;
  int threads = opt.threads > 0 ? opt.threads : default_threads();
  R.threads = threads;
  if (prims.empty()) throw InputError("no primitives");
  Clock clk;
  auto& pc = predicate_counters();
  uint64_t ex3 = pc.orient3d_exact.load(), ex2 = pc.orient2d_exact.load(), exi = pc.implicit_exact.load(),
           exd = pc.dd_decided.load();

  // validate
  Soup soup;
  // (sub-phase times of the validation, microseconds: counters validate_us_*)
  Clock vclk;
  std::vector<std::pair<std::string, int64_t>> vsub;
  auto vlap = [&](const char* n) {
    vsub.push_back({std::string("validate_us_") + n, static_cast<int64_t>(1e6 * vclk.lap())});
  };
  build_soup(prims, soup, threads);
  vlap("soup");
  std::vector<Bvh> bvhs;
  build_bvhs(soup, bvhs, threads);
  vlap("bvh");
  // self-intersecting primitives (strict: refused) are evaluated by their winding numbers
  SelfIntersections selfx;
  if (opt.validate) find_self_intersections(soup, bvhs, threads, opt.strict, selfx);
  // (counted on the input, before equivalent operands are merged away)
  const int64_t self_prims = std::count(selfx.prim.begin(), selfx.prim.end(), 1);
  const int64_t self_pairs = static_cast<int64_t>(selfx.pairs.size());
  vlap("self_intersection");
  EquivalentMap eqm;  // equivalent / complementary operands (equivalent.cpp)
  std::vector<std::pair<int32_t, int64_t>> eq_ops;
  // (a self-intersecting primitive merges only with an exact copy of its triangles, or of
  // them turned over; selfx is renumbered for the rebuilt soup)
  bool eq = merge_equivalent(prims, ops, soup, bvhs, selfx, threads, eqm, eq_ops);
  const bool winding = selfx.any();
  vlap("equivalent");
  CsgTree tree;
  tree.build(eq ? eq_ops : ops, soup.n_prims, soup.inside_out);
  std::vector<std::pair<std::string, int64_t>> exact_by_phase;
  uint64_t last_exact = ex3 + ex2 + exi;
  std::vector<std::pair<std::string, int64_t>> rss_by_phase;
  // (a /proc read costs about 40 us, the kernel formatting the whole status file: half of a
  // tiny scene's run when made after every phase. A phase ending within kRssEverySeconds of
  // the last reading reports -1, not read; the run's peak is the last phase's reading, or
  // read at the end where that phase made none.)
  constexpr double kRssEverySeconds = 1e-3;
  double last_rss_s = 0;
  auto note_exact = [&](const char* phase) {
    const double now_s = clk.since_start();
    int64_t kb = -1;
    if (now_s - last_rss_s >= kRssEverySeconds) {
      kb = peak_rss_kb();
      last_rss_s = now_s;
    }
    rss_by_phase.push_back({std::string("peak_rss_kb_after_") + phase, kb});
    uint64_t now = pc.orient3d_exact.load() + pc.orient2d_exact.load() + pc.implicit_exact.load();
    exact_by_phase.push_back({std::string("exact_in_") + phase, static_cast<int64_t>(now - last_exact)});
    last_exact = now;
  };
  R.phases.push_back({"validate", clk.lap()});
  note_exact("validate");

  // broad phase: candidate pairs (overlapping triangle boxes of different primitives) and
  // CSG-tree trimming (Sheng §6.1, trim.hpp): dead triangles; pairs of two dead ones dropped
  std::vector<int32_t> nb_begin, nb_list;
  std::vector<uint8_t> active;
  primitive_overlaps(soup, nb_begin, nb_list, active);
  for (int p = 0; p < soup.n_prims && winding; ++p)
    if (selfx.prim[p]) active[p] = 1;  // classified even when it meets no other primitive
  OctreeStats ost;
  std::vector<uint8_t> dead;
  TrimStats tst;
  KillGrid kills;  // the grid's killed cells: pseudo-intersections known before tessellating
  int64_t all_pairs = 0;
  std::vector<std::pair<int32_t, int32_t>> pairs;
  // (with_kills: the killed cells and live boxes kept, and the pairs narrowed to the needed
  // ones, KillGrid::pair_needed; the general path takes all pairs of a live triangle)
  // (dead_known: the rerun of the general path, without kills, on the first run's dead
  // triangles -- the same marks, not computed again; BVH pairs only)
  auto broad_phase = [&](bool with_kills, bool dead_known = false) {
    KillGrid* kp = with_kills ? &kills : nullptr;
    // (phases and exact counts of the first run only: a rerun counts as the general path's)
    auto phase = [&](const char* name, double sec) {
      if (!with_kills) return;
      R.phases.push_back({name, sec});
    };
    auto exact = [&](const char* name) {
      if (with_kills) note_exact(name);
    };
    if (opt.octree) {
      pairs = octree_candidate_pairs(soup, active, ost, threads);
      all_pairs = static_cast<int64_t>(pairs.size());
      phase("octree", with_kills ? clk.lap() : 0);
      exact("octree");
      if (opt.trim)
        trim_candidate_pairs(soup, tree, bvhs, nb_begin, nb_list, pairs, dead, tst, threads, opt.cell_trim, kp);
      else dead.assign(soup.n_tris(), 0);
      phase("trim", with_kills ? clk.lap() : 0);
      exact("trim");
    } else {
      // (phase "octree" keeps Sheng's name for phase 1; the broad phase is a BVH dual traversal)
      double trim_s = 0;
      pairs = trimmed_box_pairs(soup, tree, bvhs, nb_begin, nb_list, dead, tst, all_pairs, opt.trim,
                                threads, trim_s, opt.cell_trim, kp, dead_known);
      double both = with_kills ? clk.lap() : 0;
      phase("octree", both - trim_s);
      phase("trim", trim_s);
      exact("octree");
    }
    // the self-intersecting pairs join the intersection phase (never trimmed)
    pairs.insert(pairs.end(), selfx.pairs.begin(), selfx.pairs.end());
  };
  broad_phase(true);
  const std::vector<uint8_t>* wind = winding ? &selfx.prim : nullptr;

  // The ordinary pipeline (general position, with the contacts tritri.cpp handles); a
  // configuration it does not handle (UnsupportedError) is evaluated again by the general
  // path (general.hpp), from the same trimmed candidate pairs and dead triangles (kept until
  // the ordinary path has succeeded). Self-intersecting primitives
  // take the same pipeline with their own intersecting face pairs added and labels that are
  // winding numbers (classify.cpp; trimming's rays count them too, trim.cpp); a clean input
  // passes null flags everywhere (no cost to it).
  PointTable pts(&soup);
  Intersections isx;
  IntersectStats ist;
  std::vector<int32_t> tess_of;
  std::vector<FaceTess> tess;
  int64_t subtris = 0;
  ClassifyStats cst;
  OutputStats os;
  GeneralStats gst;
  std::string general_reason;
  auto run_general = [&]() {
    R.V.clear();
    R.F.clear();
    pts.reset(nullptr);
    isx = Intersections();
    tess.clear();
    // (its killed cells drop pseudo-intersections on the general path too; the pairs are
    // listed again, without the live boxes, for the same dead triangles)
    const double attempt_s = clk.lap();
    KillGrid grid = std::move(kills);
    if (grid.has_live()) {  // (the general path assumes every pair of a live triangle tested)
      kills = KillGrid();
      broad_phase(false, !opt.octree);
    }
    const double pairs_s = clk.lap();
    evaluate_general(soup, bvhs, tree, pairs, active, nb_begin, nb_list, dead, threads, R.V, R.F,
                     gst, wind, &grid, opt.convex_kill);
    pairs.clear();
    pairs.shrink_to_fit();
    R.unbounded = tree.eval_far();
    os.out_triangles = static_cast<int64_t>(R.F.size() / 3);
    os.out_vertices = static_cast<int64_t>(R.V.size() / 3);
    // (the phase holds the ordinary path's attempt and the pairs listed again too)
    R.phases.push_back({"general", attempt_s + pairs_s + clk.lap()});
    gst.us_ordinary_attempt = static_cast<int64_t>(1e6 * attempt_s);
    gst.us_pairs = static_cast<int64_t>(1e6 * pairs_s);
    note_exact("general");
  };
  {
    try {
      // intersect
      compute_intersections(soup, pairs, pts, isx, ist, threads, &dead, wind, &kills);
      R.phases.push_back({"intersection", clk.lap()});
      note_exact("intersection");

      // tessellate
      tessellate_intersected(soup, pts, isx, dead, tess_of, tess, threads, wind);
      isx = Intersections();  // (not needed later: lower peak memory)
      for (auto& t : tess) subtris += static_cast<int64_t>(t.tris.size());
      R.phases.push_back({"tessellate", clk.lap()});
      note_exact("tessellate");

      // classify
      ClassifyInput cin{&soup, &pts, &tree, &bvhs, &active, &nb_begin, &nb_list, &tess_of, &tess, &dead,
                        wind};
      cin.kills = &kills;
      ClassifyOutput cls;
      classify(cin, cls, cst, threads);
      R.unbounded = tree.eval_far();
      R.phases.push_back({"classification", clk.lap()});
      note_exact("classification");

      // output
      pairs.clear();  // (the general path's input, needed no more)
      pairs.shrink_to_fit();
      assemble_output(soup, pts, tess_of, tess, cls, R.V, R.F, os, threads);
      R.phases.push_back({"output", clk.lap()});
      note_exact("output");
      parallel_release(tess, threads);
    } catch (const UnsupportedError& e) {
      general_reason = e.what();
      run_general();
    }
  }

  R.general_reason = general_reason;
  auto C = [&](const char* n, int64_t v) { R.counters.push_back({n, v}); };
  for (auto& e : exact_by_phase) C(e.first.c_str(), e.second);
  for (auto& e : vsub) C(e.first.c_str(), e.second);
  for (auto& e : rss_by_phase) C(e.first.c_str(), e.second);
  // (the last phase's reading where it made one: nothing runs after it)
  C("peak_rss_kb", rss_by_phase.back().second >= 0 ? rss_by_phase.back().second : peak_rss_kb());
  C("equivalent_operands", eqm.equivalent);
  C("complementary_operands", eqm.complementary);
  C("equivalent_by_boundary", eqm.by_boundary);
  C("primitives", soup.n_prims);
  C("input_triangles", soup.n_tris());
  C("dropped_degenerate_triangles", soup.dropped_degenerate);
  C("octree_cells", ost.cells);
  C("critical_cells", ost.critical_cells);
  C("octree_max_depth", ost.max_depth);
  C("box_pairs", all_pairs);
  C("dead_triangles", tst.dead_triangles);
  C("trimmed_pairs", tst.trimmed_pairs);
  C("relevance_dead", tst.relevance_dead);
  C("trim_rays", tst.label_rays);
  C("trim_prim_pairs", tst.killer_pairs);
  C("cell_trim_cells", tst.cell.cells);
  C("cell_trim_dead", tst.cell.dead_triangles);
  C("cell_trim_rays", tst.cell.rays);
  C("cell_trim_nodes", tst.cell.killer_nodes);
  C("candidate_pairs", ist.candidate_pairs);
  C("intersecting_pairs", ist.intersecting_pairs);
  C("intersected_faces", ist.intersected_faces);
  C("intersection_points", pts.size() - pts.n_input());
  C("crossing_points", ist.crossings);
  C("point_contacts", ist.point_contacts);
  C("edge_contacts", ist.edge_contacts);
  C("dropped_segments", ist.dropped_segments);
  C("edge_points_added", ist.edge_points_added);
  C("sub_triangles", subtris);
  C("inter_primitive_groups", cst.inter_groups);
  C("primitives_without_overlap", cst.inactive_prims);
  C("intra_primitive_groups", cst.intra_groups);
  C("rays", cst.rays);
  C("explicit_rays", cst.explicit_rays);
  C("ray_retries", cst.ray_retries);
  C("faces_trimmed_early", cst.faces_trimmed_early);
  C("essential_pieces", os.essential_pieces);
  C("pseudo_pieces", os.pseudo_pieces);
  C("retessellated_faces", os.retessellated_faces);
  C("output_triangles", os.out_triangles);
  C("output_vertices", os.out_vertices);
  C("general_path", general_reason.empty() ? 0 : 1);
  C("self_intersecting_primitives", self_prims);
  C("self_intersecting_pairs", self_pairs);
  C("validate_star_certified", selfx.star_certified);
  C("general_segments", gst.segments);
  C("general_flat_patch_pieces", gst.flat_patch_pieces);
  C("general_one_sided_pieces", gst.one_sided_pieces);
  C("general_coplanar_pieces", gst.coplanar_pieces);
  C("general_points", gst.points);
  C("general_merged_points", gst.merged_points);
  C("general_merged_by_planes", gst.merged_by_planes);
  C("general_crossings", gst.crossings);
  C("general_covered_parts", gst.covered_parts);
  C("general_killed_pieces", gst.killed_pieces);
  C("general_convex_killed_pieces", gst.convex_killed_pieces);
  C("general_touched_faces", gst.touched_faces);
  C("general_exposed_faces", gst.exposed_faces);
  C("general_groups", gst.groups);
  C("general_covered_groups", gst.covered_groups);
  C("general_killed_groups", gst.killed_groups);
  C("general_mixed_groups", gst.mixed_groups);
  C("general_carried_groups", gst.carried_groups);
  C("general_rays", gst.rays);
  C("general_explicit_rays", gst.explicit_rays);
  C("general_tjunction_splits", gst.tjunction_splits);
  C("general_pseudo_pieces", gst.pseudo_pieces);
  C("general_retessellated_faces", gst.retessellated_faces);
  C("general_us_pieces", gst.us_pieces);
  C("general_us_points", gst.us_points);
  C("general_us_crossings", gst.us_crossings);
  C("general_us_tessellate", gst.us_tessellate);
  C("general_us_classify", gst.us_classify);
  C("general_us_output", gst.us_output);
  C("general_us_ordinary_attempt", gst.us_ordinary_attempt);
  C("general_us_pairs", gst.us_pairs);
  C("exact_orient3d", static_cast<int64_t>(pc.orient3d_exact.load() - ex3));
  C("exact_orient2d", static_cast<int64_t>(pc.orient2d_exact.load() - ex2));
  C("exact_implicit", static_cast<int64_t>(pc.implicit_exact.load() - exi));
  C("double_double_decided", static_cast<int64_t>(pc.dd_decided.load() - exd));
  return R;
}

}  // namespace ncsg
