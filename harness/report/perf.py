"""Issue #16's tables: ncsg against manifold3d on every scene of the records, with the
targets marked met or missed.

Every figure is a ratio of medians measured in the same results (``csgbench bench --suite
perf``), end to end first (what a user waits for: conversion in and out included) and
compute only beside it. A ratio with a TLE numerator is a lower bound and misses its
target; a scene without both evaluators' ok runs has no ratio and is counted as not
measured, never as met.
"""
from __future__ import annotations

from dataclasses import dataclass

from csgbench.harness.records import end_to_end_s

from .aggregate import NOT_MEASURED, NOT_RUN, Cell, format_number
from .context import CaseRef, Context
from .perf_profile import phase_table
from .ratios import COMPUTE_ONLY, END_TO_END, Ratio, here_time_ratios
from .real_scenes import quickcsg_published_times, quickcsg_scene_of
from .sheng import fit_loglog_slope, ring_cases
from .table import Table

__all__ = ["OURS", "TARGET", "SINGLE_THREAD", "RATIO_TARGET", "RING_TARGET",
           "RING_TARGET_N", "SLOPE_TARGET", "SLOPE_RANGE", "perf_tables", "ring_slope",
           "verdict_text"]

OURS, TARGET, SINGLE_THREAD = "ncsg", "manifold3d", "ncsg-1t"
RATIO_TARGET = 1.0           # ncsg / manifold3d on every scene, both ways
RING_TARGET, RING_TARGET_N = 0.5, 800
SLOPE_TARGET = 1.15          # log-log slope of time against n over ring n=100..800
SLOPE_RANGE = (100, 800)
MET, MISSED = "met", "missed"
# QuickCSG's one-core times, the target's (the paper also times 4 threads)
_QUICKCSG_ONE_CORE = ("QuickCSG (single core)", "QuickCSG (sequential)")
_TIMES = {END_TO_END: end_to_end_s, COMPUTE_ONLY: "wall_s"}   # headline first


def verdict_text(ratio: Ratio, limit: float) -> str:
    """``met`` when the ratio is a value at most ``limit``; ``missed`` when it is over (a
    TLE lower bound over the limit included); ``n/a`` when there is no ratio, or a bound
    that does not decide."""
    if ratio.value is None:
        return NOT_MEASURED
    if ratio.bound:
        return MISSED if ratio.value > limit else NOT_MEASURED
    return MET if ratio.value <= limit else MISSED


def _both(a: str, b: str) -> str:
    """Met when both are, missed when either is, else not measured."""
    return MISSED if MISSED in (a, b) else MET if a == b == MET else NOT_MEASURED


def _memory_verdict(ours: Cell, target: Cell) -> str:
    a, b = ours.median("peak_mem_mb"), target.median("peak_mem_mb")
    if a is None or b is None:
        return NOT_MEASURED
    return MET if a <= b else MISSED


def _threads(cell: Cell) -> str:
    vals = sorted({int(r["threads"]) for r in cell.ok
                   if isinstance(r.get("threads"), (int, float))})
    return ",".join(map(str, vals)) or NOT_MEASURED


def _seconds(cell: Cell, key) -> str:
    return cell.text(key, flag_wrong=False)


def _ratio_limit(ref: CaseRef) -> float:
    return RING_TARGET if _is_ring(ref) and _n(ref) == RING_TARGET_N else RATIO_TARGET


def _is_ring(ref: CaseRef) -> bool:
    return ref.case == "ring_spheres" and str(ref.param("op", "difference")) == "difference"


def _n(ref: CaseRef) -> float | None:
    try:
        return float(ref.param("n"))
    except (TypeError, ValueError):
        return None


def _compared_cases(ctx: Context) -> list[CaseRef]:
    """Cases with runs of both ncsg and manifold3d."""
    return [ref for ref in ctx.cases
            if ctx.cell(ref.spec, OURS).n_repeats and ctx.cell(ref.spec, TARGET).n_repeats]


@dataclass
class _Row:
    ref: CaseRef
    ratios: dict[str, Ratio]
    limit: float
    memory: str
    speedup: Ratio     # ncsg-1t / ncsg end to end: what the second thread gains


def _rows(ctx: Context) -> list[_Row]:
    rows = []
    for ref in _compared_cases(ctx):
        ours, target = ctx.cell(ref.spec, OURS), ctx.cell(ref.spec, TARGET)
        ratios = here_time_ratios([ours], [target], OURS, TARGET)
        one = ctx.cell(ref.spec, SINGLE_THREAD)
        speedup = (here_time_ratios([one], [ours], SINGLE_THREAD, OURS)[END_TO_END]
                   if one.n_repeats else Ratio(NOT_RUN))
        rows.append(_Row(ref, ratios, _ratio_limit(ref), _memory_verdict(ours, target),
                         speedup))
    return rows


def _scene_table(ctx: Context, rows: list[_Row]) -> Table:
    cells = []
    for row in rows:
        spec = row.ref.spec
        ours, target = ctx.cell(spec, OURS), ctx.cell(spec, TARGET)
        one = ctx.cell(spec, SINGLE_THREAD)
        e2e, comp = row.ratios[END_TO_END], row.ratios[COMPUTE_ONLY]
        cells.append([
            spec,
            _seconds(ours, end_to_end_s), _seconds(ours, "wall_s"),
            _seconds(target, end_to_end_s), _seconds(target, "wall_s"),
            e2e.text, comp.text, f"≤ {row.limit:g}",
            _both(verdict_text(e2e, row.limit), verdict_text(comp, row.limit)),
            ours.text("peak_mem_mb", flag_wrong=False), target.text("peak_mem_mb", flag_wrong=False),
            row.memory, _threads(ours),
            _seconds(one, end_to_end_s), row.speedup.text,
        ])
    return Table(
        name="perf_scenes", title="Performance vs manifold3d — every scene (issue #16)",
        columns=["Scene", "ncsg end to end (s)", "ncsg compute (s)",
                 "manifold3d end to end (s)", "manifold3d compute (s)",
                 "ncsg / manifold3d end to end", "ncsg / manifold3d compute", "Target",
                 "Time target", "ncsg memory (MB)", "manifold3d memory (MB)",
                 "Memory ≤ manifold3d", "ncsg threads", "ncsg 1 thread end to end (s)",
                 "1 thread / all threads"],
        rows=cells,
        caption=("Medians over the ok repeats of one results file, measured side by side. End "
                 "to end: convert_s + wall_s per repeat (arrays in, arrays out); compute: "
                 "wall_s alone. Time target: met when both ratios are at most the target "
                 "(0.5 on ring n=800, 1.0 elsewhere); a TLE numerator is a lower bound. "
                 "Memory: peak_mem_mb, the evaluation's increase of resident memory. "
                 "1 thread / all threads: ncsg-1t's end-to-end median over ncsg's (over 1: "
                 "the second thread helps). manifold3d's threads are its library's own (its "
                 "record has no thread count)."),
        empty_note="no scene has runs of both ncsg and manifold3d")


def ring_slope(ctx: Context, column: str, key) -> tuple[float | None, list[float]]:
    """The fitted log-log slope of ``column``'s median ``key`` over the ring_spheres
    difference cases with n in :data:`SLOPE_RANGE`, and the n it was fitted on. Only
    cases whose every repeat is ok count: a TLE point would bend the slope down."""
    lo, hi = SLOPE_RANGE
    pts = []
    for ref in ring_cases(ctx):
        n = _n(ref)
        cell = ctx.cell(ref.spec, column)
        if not _is_ring(ref) or n is None or not lo <= n <= hi or not cell.n_repeats:
            continue
        if len(cell.ok) == cell.n_repeats and cell.median(key) is not None:
            pts.append((n, cell.median(key)))
    return fit_loglog_slope([n for n, _ in pts], [t for _, t in pts]), [n for n, _ in pts]


def _span(ns: list[float]) -> str:
    return f"{int(min(ns))}–{int(max(ns))} ({len(ns)} points)" if ns else ""


def _slope_verdict(slope: float | None, span_points: int, full_points: int) -> str:
    if slope is None:
        return NOT_MEASURED
    if slope > SLOPE_TARGET:
        return MISSED
    return MET if span_points == full_points else f"{MET} on {span_points} of {full_points} points"


def _count_verdict(verdicts: list[str]) -> str:
    n_met = sum(v == MET for v in verdicts)
    n_missed = sum(v == MISSED for v in verdicts)
    n_na = len(verdicts) - n_met - n_missed
    if not verdicts:
        return NOT_MEASURED
    text = MET if n_met == len(verdicts) else MISSED if n_missed else "not decided"
    return f"{text} ({n_met} met, {n_missed} missed, {n_na} not measured)"


def _targets_table(ctx: Context, rows: list[_Row]) -> Table:
    out = []
    for what in _TIMES:
        verdicts = [verdict_text(r.ratios[what], RATIO_TARGET) for r in rows]
        worst = max((r for r in rows if r.ratios[what].value is not None),
                    key=lambda r: r.ratios[what].value, default=None)
        out.append([f"ncsg / manifold3d ≤ {RATIO_TARGET:g} on every scene ({what})",
                    f"worst {worst.ratios[what].text} ({worst.ref.spec})" if worst else NOT_MEASURED,
                    _count_verdict(verdicts)])
    ring = [r for r in rows if r.limit == RING_TARGET]
    for what in _TIMES:
        out.append([f"ncsg / manifold3d ≤ {RING_TARGET:g} on ring n={RING_TARGET_N} ({what})",
                    "; ".join(r.ratios[what].text for r in ring) or NOT_RUN,
                    _count_verdict([verdict_text(r.ratios[what], RING_TARGET) for r in ring])])
    full = len([c for c in ring_cases(ctx) if _is_ring(c) and _n(c) is not None
                and SLOPE_RANGE[0] <= _n(c) <= SLOPE_RANGE[1]])
    for what, key in _TIMES.items():
        slope, ns = ring_slope(ctx, OURS, key)
        others = [f"{col} {format_number(s)}" for col in (TARGET, SINGLE_THREAD)
                  for s, _ in [ring_slope(ctx, col, key)] if s is not None]
        out.append([f"ncsg slope ≤ {SLOPE_TARGET:g} over ring n={SLOPE_RANGE[0]}…{SLOPE_RANGE[1]} ({what})",
                    (f"{format_number(slope)} over n={_span(ns)}" if slope is not None
                     else NOT_MEASURED) + (f"; {', '.join(others)}" if others else ""),
                    _slope_verdict(slope, len(ns), full)])
    out.append(["ncsg peak memory ≤ manifold3d's on every scene",
                "; ".join(f"{r.ref.spec}" for r in rows if r.memory == MISSED) or "none over",
                _count_verdict([r.memory for r in rows])])
    for ref in _compared_cases(ctx):
        scene = quickcsg_scene_of(ref)
        times = [t for t, method in quickcsg_published_times(scene) if scene
                 and method in _QUICKCSG_ONE_CORE and scene.split()[0] in ("T1", "Sprocket")]
        if not times:
            continue
        published = min(times)
        med = ctx.cell(ref.spec, OURS).median(end_to_end_s)
        out.append([f"ncsg below QuickCSG's published time on {scene.split()[0]} "
                    f"({published:g} s, their machine, one core; ncsg end to end, all CPUs)",
                    f"{format_number(med)} s" if med is not None else
                    ctx.cell(ref.spec, OURS).text(end_to_end_s),
                    NOT_MEASURED if med is None else MET if med < published else MISSED])
    return Table(
        name="perf_targets", title="Performance vs manifold3d — issue #16's targets",
        columns=["Target", "Measured", "Verdict"], rows=out if rows else [],
        caption=("From the per-scene table above (same records). Slopes: least-squares "
                 "slope of log(median time) on log(n) over the ring_spheres difference cases "
                 "whose every repeat is ok; manifold3d's and ncsg-1t's beside ncsg's. "
                 "not decided: some scenes lack a ratio (an evaluator failed or was not run) "
                 "and none missed."),
        empty_note="no scene has runs of both ncsg and manifold3d")


def perf_tables(ctx: Context) -> list[Table]:
    """The per-scene ratios, the targets, and where ncsg's time goes on each scene."""
    rows = _rows(ctx)
    return [_scene_table(ctx, rows), _targets_table(ctx, rows), phase_table(ctx, OURS)]
