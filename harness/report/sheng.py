"""Tables after Sheng et al. 2018: Table 1 (large CSGs), Table 2 (Ring with n spheres),
Table 3 (output triangles) and the peak memory of §7.3, each beside the published one."""
from __future__ import annotations

import math

import numpy as np

from .aggregate import NOT_RUN, Cell, format_count, format_number
from .common import MARK_LEGEND, PublishedTables, Transcribed, evaluator_cells, ours_hardware_note
from .context import CaseRef, Context
from .published import (PAPERS, SHENG_COUNTERPARTS, SHENG_SYSTEMS, paper_value,
                        published_table, sheng_scene_of)
from .ratios import (disagreement_column_note, here_ratio, paper_ratio, paper_ratio_of,
                     ratio_cells, ratio_headers)
from .table import Table

__all__ = ["PHASE_GROUPS", "phase_value", "table1_cases", "ring_cases", "sheng_tables",
           "fit_loglog_slope"]

# Sheng's phases 1-3 and the ncsg phase keys summed into each: octree construction (§4),
# intersection (§5), classification (§6: grouping, tessellation, sub-triangle classification).
PHASE_GROUPS = (
    ("octree", ("octree",)),
    ("intersection", ("intersect", "intersection")),
    ("classification", ("classify", "classification", "group", "grouping",
                        "tessellate", "tessellation")),
)
# Cases reported in tables of their own, not in Table 1 (unless they reproduce a Table 1 scene).
_NOT_TABLE1 = {"ring_spheres", "pair", "equivalent", "cube_grid", "complementary", "disjoint",
               "csg", "scad",   # others' scenes: the "Real scenes" table
               "non_manifold", "unbounded", "intra_mesh_disjoint", "inter_mesh_disjoint"}
_TIME_LIMIT = PAPERS["sheng2018"].time_limit_s
# What Sheng et al.'s times include, where it changes which of our ratios to read.
PAPER_TIMES_INCLUDE = (
    "What the paper's times include: Sheng et al.'s own total includes building their "
    "half-edge structure (§7.1), and CGAL Nef's time likely includes building the Nef "
    "polyhedra from the meshes; here that is conversion (convert_s, which for cgal-nef is "
    "the input check, the Nef construction and the conversion back), so for the CGAL Nef "
    "column the end-to-end ratio is the closer match to the paper's.")
PUBLISHED = PublishedTables("sheng", "sheng2018", PAPER_TIMES_INCLUDE, {
    "table1": Transcribed("Sheng Table 1 (published) — time (s)",
                          "TLE over 2,000 s; MLE out of memory; Fail no or a wrong result; "
                          "blank: phase not legible in the paper."),
    "table2": Transcribed("Sheng Table 2 (published) — Ring with n spheres, time (s)",
                          "blank: not run by Sheng et al."),
    "table3": Transcribed("Sheng Table 3 (published) — triangles in the result", times=False),
    "memory": Transcribed("Sheng §7.3 (published, from the text) — memory",
                          "The paper gives memory only in its text; these are its claims (1 GB "
                          "taken as 1024 MB).", times=False,
                          transcription="sheng2018_memory_text"),
})


def phase_value(record: dict, keys: tuple[str, ...]) -> float | None:
    """The sum of a record's phases among ``keys`` (None when it has none of them)."""
    phases = record.get("phases")
    if not isinstance(phases, dict):
        return None
    vals = [phases[k] for k in keys if isinstance(phases.get(k), (int, float))]
    return float(sum(vals)) if vals else None


def table1_cases(ctx: Context) -> list[CaseRef]:
    """The scenes of Table 1: every case but those with tables of their own, plus any case
    that reproduces one of Sheng's Table 1 examples."""
    return [c for c in ctx.cases
            if sheng_scene_of(c.case, c.params) or c.case not in _NOT_TABLE1]


def ring_cases(ctx: Context) -> list[CaseRef]:
    """ring_spheres cases, by operation then number of spheres."""
    refs = ctx.cases_named("ring_spheres")
    return sorted(refs, key=lambda c: (str(c.param("op", "")), _num(c.param("n"))))


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.inf


def _counterpart_pairs(ctx: Context) -> list[tuple[str, str, str]]:
    """(our column, published column key, its printed name) for the ratio numerators."""
    out = []
    for ev in ("libigl-nary", "cgal-nef"):
        for col in ctx.columns_of(ev) or [ev]:
            out.append((col, SHENG_COUNTERPARTS[ev], SHENG_SYSTEMS[SHENG_COUNTERPARTS[ev]]))
    return out


def _ncsg_column(ctx: Context) -> str:
    cols = ctx.ncsg_columns()
    return cols[0] if cols else "ncsg"


# ---------------------------------------------------------------------------------------
# Table 1

def _phase_keys_present(ctx: Context, refs: list[CaseRef]) -> set[str]:
    keys: set[str] = set()
    for ref in refs:
        for col in ctx.ncsg_columns():
            for r in ctx.cell(ref.spec, col).ok:
                if isinstance(r.get("phases"), dict):
                    keys |= set(r["phases"])
    return keys


def _table1_ours(ctx: Context) -> Table:
    refs = table1_cases(ctx)
    ncsg_cols = ctx.ncsg_columns()
    phase_headers = [f"{col} {i + 1}: {name} (s)" for col in ncsg_cols
                     for i, (name, _) in enumerate(PHASE_GROUPS)]
    columns = (["Scene", "Sheng example", "Faces total", "Faces min", "Faces max", "Primitives"]
               + [f"{c} (s)" for c in ctx.columns] + phase_headers)
    rows = []
    for ref in refs:
        facts = [format_count(ctx.case_fact(ref.spec, k)) if ctx.case_fact(ref.spec, k) is not None
                 else "n/a" for k in ("faces_total", "faces_min", "faces_max", "n_primitives")]
        phases = []
        for col in ncsg_cols:
            cell = ctx.cell(ref.spec, col)
            for _, keys in PHASE_GROUPS:
                phases.append(cell.text(lambda r, keys=keys: phase_value(r, keys), flag_wrong=False))
        rows.append([ref.spec, sheng_scene_of(ref.case, ref.params) or ""] + facts
                    + evaluator_cells(ctx, ref.spec, "wall_s") + phases)
    present = _phase_keys_present(ctx, refs)
    groups = "; ".join(f"phase {i + 1} = {'+'.join(k for k in keys if k in present) or 'none recorded'}"
                       for i, (_, keys) in enumerate(PHASE_GROUPS))
    return Table(
        name="sheng_table1",
        title="Sheng Table 1 — large CSGs: median evaluation time, compute only (s)",
        columns=columns, rows=rows,
        caption=(f"{ours_hardware_note(ctx)} Compute only (wall_s): wall time of the "
                 "evaluation alone, without converting into and out of each library's "
                 "structures (convert_s; both in the summary table). "
                 f"ncsg's phases are medians of the summed phase timings ({groups})."),
        notes=[MARK_LEGEND])


def _ratio_frame(ctx: Context, table: str):
    """What a ratio table compares: the published table, ncsg's column (the denominator) and
    the (column, paper key, printed name) of each evaluator the paper also timed."""
    return published_table(table), _ncsg_column(ctx), _counterpart_pairs(ctx)


def _table1_ratios(ctx: Context) -> Table:
    pub, den_col, pairs = _ratio_frame(ctx, "sheng2018_table1")
    columns = ["Sheng example", "Scene here"]
    for col, key, printed in pairs:
        columns += ratio_headers(f"{printed} / Sheng (paper)", col, den_col)
    columns.append("Paper vs here")
    matched: dict[str, list[CaseRef]] = {}
    for ref in table1_cases(ctx):
        ex = sheng_scene_of(ref.case, ref.params)
        if ex:
            matched.setdefault(ex, []).append(ref)
    rows = []
    for _, prow in pub.iterrows():
        ex = prow["example"]
        den_paper = paper_value(prow["ours_total_s"], _TIME_LIMIT)
        for ref in matched.get(ex, [None]):
            row, notes = [ex, ref.spec if ref else NOT_RUN], []
            for col, key, _ in pairs:
                cells, note = ratio_cells(
                    paper_ratio_of(paper_value(prow[f"{key}_s"], _TIME_LIMIT), den_paper),
                    [ctx.cell(ref.spec, col)] if ref else [],
                    [ctx.cell(ref.spec, den_col)] if ref else [], col, den_col)
                row += cells
                notes.append(note)
            rows.append(row + ["; ".join(n for n in notes if n)])
    return Table(
        name="sheng_table1_ratios",
        title="Sheng Table 1 — time ratios to the method under test, paper and here "
              "(compute only and end to end)",
        columns=columns, rows=rows,
        caption=("Sheng's LibiGL column is Zhou et al.'s mesh arrangements (our libigl-nary); "
                 "the paper's TLE (over 2,000 s) and ours (over the record's time limit) give "
                 "lower bounds. " + PAPER_TIMES_INCLUDE),
        notes=["Ratios here are of medians over ok repeats of one run, so they compare across "
               "machines; the paper's absolute times do not. Compute only: wall_s; end to "
               "end: convert_s + wall_s of each repeat.", disagreement_column_note()])


# ---------------------------------------------------------------------------------------
# Table 2

def _table2_ours(ctx: Context) -> Table:
    refs = ring_cases(ctx)
    rows = [[format_count(ref.param("n")) if isinstance(ref.param("n"), (int, float)) else str(ref.param("n")),
             str(ref.param("op", "")), ref.spec] + evaluator_cells(ctx, ref.spec, "wall_s")
            for ref in refs]
    return Table(
        name="sheng_table2",
        title="Sheng Table 2 — Ring with n spheres: median time, compute only (s)",
        columns=["Spheres", "Op", "Case"] + [f"{c} (s)" for c in ctx.columns], rows=rows,
        caption=(f"{ours_hardware_note(ctx)} Every n of ring_spheres in the results; "
                 "compute only (wall_s, without the conversion convert_s)."),
        notes=[MARK_LEGEND], empty_note="no ring_spheres records in the results")


def _table2_ratios(ctx: Context) -> Table:
    pub = published_table("sheng2018_table2")
    by_n = {}
    for ref in ring_cases(ctx):
        by_n.setdefault(_num(ref.param("n")), []).append(ref)
    den_col = _ncsg_column(ctx)
    pairs = _counterpart_pairs(ctx)
    columns = ["Spheres", "Case here"]
    for col, key, printed in pairs:
        columns += ratio_headers(f"{printed} / Sheng (paper)", col, den_col)
    columns.append("Paper vs here")
    rows = []
    for _, prow in pub.iterrows():
        n = float(prow["spheres"])
        den_paper = paper_value(prow["ours_s"])
        for ref in by_n.get(n, [None]):
            row, notes = [prow["spheres"], ref.spec if ref else NOT_RUN], []
            for col, key, _ in pairs:
                cells, note = ratio_cells(
                    paper_ratio_of(paper_value(prow[f"{key}_s"]), den_paper),
                    [ctx.cell(ref.spec, col)] if ref else [],
                    [ctx.cell(ref.spec, den_col)] if ref else [], col, den_col)
                row += cells
                notes.append(note)
            rows.append(row + ["; ".join(n for n in notes if n)])
    return Table(name="sheng_table2_ratios",
                 title="Sheng Table 2 — time ratios to the method under test, paper and here "
                       "(compute only and end to end)",
                 columns=columns, rows=rows,
                 caption=("Paper: blank cells were not run by Sheng et al., so they have no "
                          "ratio. " + PAPER_TIMES_INCLUDE),
                 notes=["Compute only: wall_s; end to end: convert_s + wall_s of each repeat.",
                        disagreement_column_note()])


def fit_loglog_slope(ns, times) -> float | None:
    """Least-squares slope of log(time) against log(n); None with fewer than 2 distinct n."""
    pts = [(float(n), float(t)) for n, t in zip(ns, times)
           if n is not None and t is not None and float(n) > 0 and float(t) > 0]
    if len({n for n, _ in pts}) < 2:
        return None
    x = np.log([n for n, _ in pts])
    y = np.log([t for _, t in pts])
    return float(np.polyfit(x, y, 1)[0])


def ring_series(ctx: Context, column: str, op=None) -> list[tuple[float, Cell]]:
    """(n, cell) of a column over the ring_spheres cases (of one op, if given)."""
    out = []
    for ref in ring_cases(ctx):
        if op is not None and ref.param("op") != op:
            continue
        out.append((_num(ref.param("n")), ctx.cell(ref.spec, column)))
    return out


def _table2_slopes(ctx: Context) -> Table:
    pub = published_table("sheng2018_table2")
    ops = sorted({str(c.param("op", "")) for c in ring_cases(ctx)})
    rows = []
    inverse = {v: k for k, v in SHENG_COUNTERPARTS.items()}
    paper_done = set()

    def paper_slope(key: str) -> tuple[str, str]:
        col = f"{key}_s"
        pts = [(float(n), paper_value(t).value) for n, t in zip(pub["spheres"], pub[col])]
        pts = [(n, t) for n, t in pts if t is not None]
        s = fit_loglog_slope([n for n, _ in pts], [t for _, t in pts])
        rng = f"{int(min(n for n, _ in pts))}–{int(max(n for n, _ in pts))}" if pts else ""
        return (format_number(s) if s is not None else "n/a"), rng

    for col in ctx.columns:
        for op in ops:
            series = [(n, c.median("wall_s")) for n, c in ring_series(ctx, col, op or None)]
            series = [(n, t) for n, t in series if t is not None]
            s = fit_loglog_slope([n for n, _ in series], [t for _, t in series])
            rng = f"{int(min(n for n, _ in series))}–{int(max(n for n, _ in series))}" if series else ""
            key = SHENG_COUNTERPARTS.get(col.split("[")[0])
            p_s, p_rng = paper_slope(key) if key else (NOT_RUN, "")
            if key:
                paper_done.add(key)
            rows.append([col, op, format_number(s) if s is not None else "n/a", rng,
                         SHENG_SYSTEMS.get(key, ""), p_s, p_rng])
    if ops:
        for key, printed in SHENG_SYSTEMS.items():
            if key not in paper_done and f"{key}_s" in pub.columns:
                p_s, p_rng = paper_slope(key)
                rows.append([inverse.get(key, NOT_RUN), "", NOT_RUN, "", printed, p_s, p_rng])
    return Table(
        name="sheng_table2_slopes",
        title="Sheng Table 2 — fitted log–log slope of time against spheres",
        columns=["Evaluator", "Op", "Slope here", "n here", "Published system", "Slope paper",
                 "n paper"],
        rows=rows,
        caption=("Least-squares slope of log(median time) on log(n) over the ok points; "
                 "1 is linear growth; times here compute only (wall_s). The paper's slopes "
                 "are fitted the same way to its Table 2 as published."),
        empty_note="no ring_spheres records in the results")


# ---------------------------------------------------------------------------------------
# Table 3 and memory

def _table3_ours(ctx: Context) -> Table:
    refs = ctx.cases_named("cube_sphere_sphere")
    rows = [[ref.spec] + evaluator_cells(ctx, ref.spec, "tris_out", format_count) for ref in refs]
    return Table(name="sheng_table3", title="Sheng Table 3 — triangles in the result",
                 columns=["Scene"] + ctx.columns, rows=rows,
                 caption="Cube ∪ Sphere1 ∩ Sphere2: output triangles (median over ok repeats).",
                 notes=[MARK_LEGEND], empty_note="no cube_sphere_sphere records in the results")


def _table3_ratios(ctx: Context) -> Table:
    pub, den_col, pairs = _ratio_frame(ctx, "sheng2018_table3")
    columns = ["Sheng scene", "Scene here"]
    for col, key, printed in pairs:
        columns += [f"{printed} / Sheng (paper)", f"{col} / {den_col} (here)"]
    rows = []
    refs = ctx.cases_named("cube_sphere_sphere") or [None]
    for _, prow in pub.iterrows():
        for ref in refs:
            row = [prow["scene"], ref.spec if ref else NOT_RUN]
            for col, key, _ in pairs:
                row.append(paper_ratio(paper_value(prow[key]), paper_value(prow["ours"])))
                row.append(here_ratio([ctx.cell(ref.spec, col)], [ctx.cell(ref.spec, den_col)],
                                      col, den_col, key="tris_out") if ref else NOT_RUN)
            rows.append(row)
    return Table(name="sheng_table3_ratios",
                 title="Sheng Table 3 — output triangles relative to the method under test",
                 columns=columns, rows=rows,
                 caption="Triangle counts depend on the input resolution; compare like with like.")


def _memory_ours(ctx: Context) -> Table:
    refs = table1_cases(ctx)
    rows = [[ref.spec, sheng_scene_of(ref.case, ref.params) or ""]
            + evaluator_cells(ctx, ref.spec, "peak_mem_mb", flag_wrong=False) for ref in refs]
    return Table(name="sheng_memory", title="Sheng §7.3 — peak memory (MB)",
                 columns=["Scene", "Sheng example"] + [f"{c} (MB)" for c in ctx.columns],
                 rows=rows,
                 caption=(f"{ours_hardware_note(ctx)} Resident high-water mark during the "
                          "evaluation minus the resident size before it; median over ok repeats."),
                 notes=[MARK_LEGEND])


def sheng_tables(ctx: Context) -> list[Table]:
    """Every Sheng et al. table: ours, the published one, and the comparable ratios."""
    return [
        _table1_ours(ctx),
        PUBLISHED.table("table1"),
        _table1_ratios(ctx),
        _table2_ours(ctx),
        PUBLISHED.table("table2"),
        _table2_ratios(ctx),
        _table2_slopes(ctx),
        _table3_ours(ctx),
        PUBLISHED.table("table3"),
        _table3_ratios(ctx),
        _memory_ours(ctx),
        PUBLISHED.table("memory"),
    ]
