"""Tables after Barki et al. 2015: Table 1 (pairs of real models), Table 2 (equivalent
operands), Table 4 (Hausdorff distance to the reference) and Table 5 (topology)."""
from __future__ import annotations

from collections import defaultdict

from .aggregate import NOT_RUN, WRONG_RESULT_TOLERANCE, is_wrong_result
from .common import MARK_LEGEND, PublishedTables, Transcribed, evaluator_cells, ours_hardware_note
from .context import CaseRef, Context
from .published import (TOPOLOGY_ROWS, barki_operand_row, barki_pair_row, paper_value,
                        published_table, topology_row_of)
from .ratios import disagreement_column_note, paper_ratio_of, ratio_cells, ratio_headers
from .style import base_evaluator, evaluator_order
from .table import Table

__all__ = ["barki_tables", "topology_evidence", "topology_verdict"]

_OPS_ONE_PASS = ("union", "intersection")
# What Barki et al.'s times include, where it changes which of our ratios to read.
PAPER_TIMES_INCLUDE = (
    "What the paper's times include: Barki et al.'s own time includes their pre-processing "
    "(Table 1's Prep. column), and CGAL Nef's likely includes building the Nef polyhedra "
    "from the meshes; here that is conversion (convert_s: for cgal-nef the input check, the "
    "Nef construction and the conversion back), so the end-to-end ratio is the closer match "
    "to the paper's.")
PUBLISHED = PublishedTables("barki", "barki2015", PAPER_TIMES_INCLUDE, {
    "table1": Transcribed("Barki Table 1 (published) — pairs of real models, time (s)",
                          "NO failed; NO* boundaries or degenerate elements; NO** limits or "
                          "inconsistent input (PGBT's own reasons)."),
    "table2": Transcribed("Barki Table 2 (published) — equivalent operands, time (s)",
                          "NO failed."),
    "table4": Transcribed("Barki Table 4 (published) — Hausdorff distance to CGAL Nef",
                          "Hausdorff distance to CGAL Nef's result by Metro sampling, model "
                          "units.", times=False, transcription="barki2015_table4_hausdorff"),
    "table5": Transcribed("Barki Table 5 (published) — topology",
                          "YES handled; NO1 accepted but failed; NO2 rejected.", times=False,
                          transcription="barki2015_table5_topology", row_labels=TOPOLOGY_ROWS),
})


def _pair_of(ref: CaseRef) -> tuple[str, str]:
    return str(ref.param("a", "?")), str(ref.param("b", "?"))


def _pair_cases(ctx: Context) -> list[CaseRef]:
    return sorted(ctx.cases_named("pair"), key=lambda r: (_pair_of(r), str(r.param("op", ""))))


def _equivalent_cases(ctx: Context) -> list[CaseRef]:
    return sorted(ctx.cases_named("equivalent"),
                  key=lambda r: (str(r.param("model", "")), str(r.param("op", ""))))


def _paper_pair_label(ref: CaseRef, table: str = "barki2015_table1") -> str:
    i = barki_pair_row(*_pair_of(ref), table=table)
    if i is None:
        return ""
    row = published_table(table).iloc[i]
    return f"{row['p']}, {row['q']}"


def _table1_ours(ctx: Context) -> Table:
    rows = [[f"{a}, {b}", str(ref.param("op", "")), _paper_pair_label(ref), ref.spec]
            + evaluator_cells(ctx, ref.spec, "wall_s")
            for ref in _pair_cases(ctx) for a, b in [_pair_of(ref)]]
    return Table(name="barki_table1",
                 title="Barki Table 1 — pairs of real models: median time, compute only (s)",
                 columns=["Pair", "Op", "Barki pair", "Case"] + [f"{c} (s)" for c in ctx.columns],
                 rows=rows,
                 caption=(f"{ours_hardware_note(ctx)} Compute only (wall_s, without the "
                          "conversion convert_s). One operation per run (Barki et al. time "
                          "union and intersection in one pass)."),
                 notes=[MARK_LEGEND], empty_note="no pair records in the results")


def _union_intersection(refs: list[CaseRef]) -> list[CaseRef]:
    """The runs Barki's one pass stands for: union and intersection (else all there are)."""
    return [r for r in refs if r.param("op") in _OPS_ONE_PASS] or refs


def _ratio_table(ctx: Context, name: str, title: str, table: str, label_of_row, group_of) -> Table:
    """Nef / Barki (paper) beside cgal-nef / ncsg (here, both ways), per published row."""
    pub = published_table(table)
    groups: dict[int, list[CaseRef]] = defaultdict(list)
    for ref in ctx.cases:
        i = group_of(ref)
        if i is not None:
            groups[i].append(ref)
    den_cols = ctx.columns_of("ncsg") or ["ncsg"]
    num_cols = ctx.columns_of("cgal-nef") or ["cgal-nef"]
    columns = ["Barki row", "Cases here"]
    for n in num_cols:
        for d in den_cols:
            columns += ratio_headers("Nef / Barki (paper)", n, d)
    columns += ["Ops summed here", "Paper vs here"]
    rows = []
    for i, prow in pub.iterrows():
        here = groups.get(int(i), [])
        refs = _union_intersection(here)
        paper = paper_ratio_of(paper_value(prow["nef_s"]), paper_value(prow["ours_s"]))
        row, notes = [label_of_row(prow), "; ".join(r.spec for r in here) or NOT_RUN], []
        for n in num_cols:
            for d in den_cols:
                cells, note = ratio_cells(paper, [ctx.cell(r.spec, n) for r in refs],
                                          [ctx.cell(r.spec, d) for r in refs], n, d)
                row += cells
                notes.append(note)
        ops = "+".join(str(r.param("op", "")) for r in refs) or NOT_RUN
        rows.append(row + [ops, "; ".join(x for x in notes if x)])
    return Table(name=name, title=title + " (compute only and end to end)",
                 columns=columns, rows=rows,
                 caption=("Barki's \"ours\" is their own exact method; the exact evaluator under "
                          "test here, ncsg, takes its place. Their times cover union and "
                          "intersection in one pass, so ours sum the two runs' medians. "
                          + PAPER_TIMES_INCLUDE),
                 notes=["n/a: one side has no time (its mark says why). Compute only: wall_s; "
                        "end to end: convert_s + wall_s of each repeat.",
                        disagreement_column_note()])


def _table2_ours(ctx: Context) -> Table:
    rows = []
    for ref in _equivalent_cases(ctx):
        i = barki_operand_row(ref.param("model"))
        paper = published_table("barki2015_table2").iloc[i]["operand"] if i is not None else ""
        rows.append([str(ref.param("model", "")), str(ref.param("op", "")), paper, ref.spec]
                    + evaluator_cells(ctx, ref.spec, "wall_s"))
    return Table(name="barki_table2",
                 title="Barki Table 2 — equivalent operands (P op P): median time, compute only (s)",
                 columns=["Operand", "Op", "Barki operand", "Case"] + [f"{c} (s)" for c in ctx.columns],
                 rows=rows, caption=f"{ours_hardware_note(ctx)} Compute only (wall_s, "
                                    "without the conversion convert_s).", notes=[MARK_LEGEND],
                 empty_note="no equivalent records in the results")


def _exact_cell(cell) -> str:
    """Whether the runs of a cell returned P itself: ``= P``, ``≠ P (why)``, or the marks of
    a run that did not finish (``TLE``...), ``not checked`` when no output mesh was kept."""
    if not cell.records:
        return NOT_RUN
    checked = [r for r in cell.ok if r.get("exact_match") is not None]
    if not checked:
        if not cell.ok:
            return cell.text("wall_s", lambda v: "")
        why = next((r.get("exact_match_detail") for r in cell.ok
                    if r.get("exact_match_detail")), "")
        return f"not checked{f' ({why})' if why else ''}"
    bad = [r for r in checked if not r["exact_match"]]
    if bad:
        return f"≠ P ({bad[0].get('exact_match_detail', '')})"
    return "= P"


def _table2_exact(ctx: Context) -> Table:
    rows = []
    for ref in _equivalent_cases(ctx):
        rows.append([str(ref.param("model", "")), str(ref.param("op", "")), ref.spec]
                    + [_exact_cell(ctx.cell(ref.spec, col)) for col in ctx.columns])
    return Table(name="barki_table2_exact",
                 title="Barki Table 2 — does P op P return P itself? (triangle for triangle, "
                       "bit-identical vertices)",
                 columns=["Operand", "Op", "Case"] + list(ctx.columns), rows=rows,
                 notes=["= P: every checked run's output is exactly P's triangles (any vertex "
                        "numbering and face order); ≠ P: how many differ (a Hausdorff distance "
                        "of 0 would not show one rounded coordinate). Only runs whose mesh was "
                        "kept are checked.", MARK_LEGEND],
                 empty_note="no equivalent records in the results")


def _reference_of(ctx: Context, spec: str) -> str:
    refs = []
    for col in ctx.columns:
        for r in ctx.cell(spec, col).records:
            if r.get("reference") and r["reference"] not in refs:
                refs.append(str(r["reference"]))
    return ", ".join(refs) or "n/a"


def _table4_ours(ctx: Context) -> Table:
    rows = [[f"{a}, {b}", str(ref.param("op", "")), _reference_of(ctx, ref.spec), ref.spec]
            + evaluator_cells(ctx, ref.spec, "hausdorff", flag_wrong=False)
            for ref in _pair_cases(ctx) for a, b in [_pair_of(ref)]]
    return Table(name="barki_table4",
                 title="Barki Table 4 — Hausdorff distance to the reference (model units)",
                 columns=["Pair", "Op", "Reference", "Case"] + ctx.columns, rows=rows,
                 caption=("Symmetric Hausdorff distance of each result to the reference "
                          "evaluator's (Barki et al.'s reference is CGAL Nef); median over ok "
                          "repeats."),
                 notes=[MARK_LEGEND], empty_note="no pair records in the results")


# ---------------------------------------------------------------------------------------
# Table 5: topology

def _identity_outcome(verdict) -> str | None:
    v = str(verdict)
    if v == "pass":
        return "pass"
    if v in ("fail", "error"):
        return "fail"
    if v == "unsupported":
        return "rejected"
    return None


def _run_outcome(rec: dict) -> str | None:
    status = rec.get("status")
    if status == "invalid_input":
        status = rec.get("evaluator_status")  # what the evaluator itself did with the input
    if status == "ok":
        return "fail" if is_wrong_result(rec) else "pass"
    if status in ("fail", "tle", "mle"):
        return "fail"
    if status == "unsupported":
        return "rejected"
    return None  # unavailable, skipped, or an input the harness refused


def topology_evidence(ctx: Context) -> dict[tuple[str, str], list[str]]:
    """Outcomes (pass / fail / rejected) per (Table 5 row, evaluator) from identity verdicts
    of the topology families (a record's own ``topology`` key first, else its family) and
    from runs of the topology cases."""
    evidence: dict[tuple[str, str], list[str]] = defaultdict(list)
    ids = ctx.data.identities
    if not ids.empty and "family" in ids:
        for rec in ids.to_dict("records"):
            row = topology_row_of(rec.get("topology")) or topology_row_of(rec.get("family"))
            out = _identity_outcome(rec.get("verdict"))
            if row and out and rec.get("evaluator"):
                evidence[(row, str(rec["evaluator"]))].append(out)
    for (spec, col), cell in ctx.cells.items():
        for rec in cell.records:
            row = topology_row_of(rec.get("case"))
            out = _run_outcome(rec)
            if row and out:
                evidence[(row, base_evaluator(col))].append(out)
    return evidence


def topology_verdict(outcomes: list[str]) -> str:
    """Barki's mark: YES all passed, NO1 accepted but failed, NO2 rejected, — no test."""
    if not outcomes:
        return NOT_RUN
    n, passed = len(outcomes), outcomes.count("pass")
    if "fail" in outcomes:
        mark = "NO1"
    elif "rejected" in outcomes:
        mark = "NO2"
    else:
        mark = "YES"
    return f"{mark} {passed}/{n}"


def _topology_evaluators(ctx: Context) -> list[str]:
    names = {base_evaluator(c) for c in ctx.columns} | set(ctx.data.identity_evaluators)
    return evaluator_order(names)


def _table5_ours(ctx: Context) -> Table:
    evidence = topology_evidence(ctx)
    evaluators = _topology_evaluators(ctx)
    rows = [[label] + [topology_verdict(evidence.get((key, ev), [])) for ev in evaluators]
            for key, label in TOPOLOGY_ROWS.items()]
    return Table(
        name="barki_table5", title="Barki Table 5 — topology capabilities",
        columns=["Topology"] + evaluators, rows=rows,
        caption=("YES every test passed; NO1 accepted but failed (a wrong result, an error, "
                 "TLE or MLE) in at least one; NO2 rejected (unsupported) in at least one and "
                 "failed in none; n/m tests passed out of m. Evidence: identity-test verdicts "
                 "of the families non_manifold, unbounded, intra_mesh_disjoint, "
                 "inter_mesh_disjoint (and others named after a row), and runs of the cases "
                 "cube_grid (non-manifoldness), disjoint, equivalent, complementary."),
        notes=[f"— no test of that topology for that evaluator in the results. An ok run "
               f"counts as failed when its result is over {WRONG_RESULT_TOLERANCE:g} from the "
               "reference; invalid_input counts by what the evaluator itself did."])


# Barki's published columns beside the evaluators that stand for them here: CGAL Nef is the
# same library; kigumi is the public implementation of Barki's own method; ncsg is the exact
# evaluator under test.
_TABLE5_PAIRS = (("nef", "Nef", "cgal-nef"), ("ours", "Barki", "kigumi"))


def _mark(verdict: str) -> str:
    """The mark of a verdict ("YES 4/4" -> "YES"); NOT_RUN stays NOT_RUN."""
    return verdict.split(" ", 1)[0]


def _table5_differences(paper: dict[str, str], here: dict[str, str]) -> str:
    """Where the paper's mark and the one computed here differ, cell by cell."""
    out = []
    for col, label, ev in _TABLE5_PAIRS:
        got = here[ev]
        if got == NOT_RUN:
            out.append(f"{ev}: not tested")
        elif _mark(got) != str(paper[col]):
            out.append(f"{ev} {_mark(got)} where {label} (paper) {paper[col]}")
    return "; ".join(out) or "same"


def _table5_comparison(ctx: Context) -> Table:
    pub = published_table("barki2015_table5_topology")
    evidence = topology_evidence(ctx)
    rows = []
    for _, prow in pub.iterrows():
        key = prow["topology"]
        here = {ev: topology_verdict(evidence.get((key, ev), []))
                for ev in ("cgal-nef", "kigumi", "ncsg")}
        rows.append([TOPOLOGY_ROWS.get(key, key), prow["nef"], here["cgal-nef"], prow["ours"],
                     here["kigumi"], here["ncsg"], _table5_differences(prow, here)])
    return Table(name="barki_table5_comparison",
                 title="Barki Table 5 — CGAL Nef and Barki's method, paper and here",
                 columns=["Topology", "Nef (paper)", "cgal-nef (here)", "Barki (paper)",
                          "kigumi (here)", "ncsg (here)", "Paper vs here"],
                 rows=rows,
                 caption=("kigumi is the public implementation of Barki et al.'s algorithm "
                          "(enhanced); its row is computed from its runs here. ncsg, the exact "
                          "evaluator under test, stands beside them."),
                 notes=["Paper vs here: each cell whose mark here differs from the paper's "
                        "(cgal-nef against Nef, kigumi against Barki)."])




def barki_tables(ctx: Context) -> list[Table]:
    """Every Barki et al. table: ours, the published one, and the comparable ratios."""
    return [
        _table1_ours(ctx),
        PUBLISHED.table("table1"),
        _ratio_table(ctx, "barki_table1_ratios",
                     "Barki Table 1 — CGAL Nef relative to the exact method, paper and here",
                     "barki2015_table1", lambda prow: f"{prow['p']}, {prow['q']}",
                     lambda ref: barki_pair_row(*_pair_of(ref)) if ref.case == "pair" else None),
        _table2_ours(ctx),
        _table2_exact(ctx),
        PUBLISHED.table("table2"),
        _ratio_table(ctx, "barki_table2_ratios",
                     "Barki Table 2 — CGAL Nef relative to the exact method, paper and here",
                     "barki2015_table2", lambda prow: prow["operand"],
                     lambda ref: barki_operand_row(ref.param("model"))
                     if ref.case == "equivalent" else None),
        _table4_ours(ctx),
        PUBLISHED.table("table4"),
        _table5_ours(ctx),
        PUBLISHED.table("table5"),
        _table5_comparison(ctx),
    ]
