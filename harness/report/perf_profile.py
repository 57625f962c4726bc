"""Where ncsg's time goes on each scene of the records (issue #16 wants the profile of every
missed target beside the ratios): the median share of each of ncsg's phases, and the largest
sub-phase of the validation and of the general path.

The phases are ncsg's own timers (the record's ``phases``, seconds); the sub-phases are its
counters ``validate_us_*`` and ``general_us_*`` (microseconds). Shares are of the summed
phases, which is the evaluation without the binding's array copies.
"""
from __future__ import annotations

from .aggregate import Cell
from .context import Context
from .table import Table

__all__ = ["PHASES", "SUB_PHASE_PREFIXES", "phase_table"]

# ncsg's phases in pipeline order; "octree" is the broad phase (Sheng's name for phase 1),
# "general" the general path (coplanar overlaps, self-intersections), when it ran
PHASES = ("validate", "octree", "trim", "intersection", "tessellate", "classification",
          "output", "general")
SUB_PHASE_PREFIXES = ("validate_us_", "general_us_")


def _phase(rec: dict, name: str) -> float | None:
    """A phase's seconds in one record: 0 for a phase the record's evaluation did not run."""
    phases = rec.get("phases")
    return float(phases.get(name) or 0.0) if isinstance(phases, dict) and phases else None


def _sub_phases(rec: dict) -> dict[str, float]:
    counters = rec.get("counters") or {}
    return {k: float(v) * 1e-6 for k, v in counters.items()
            if k.startswith(SUB_PHASE_PREFIXES) and isinstance(v, (int, float))}


def _largest_sub_phase(cell: Cell, total: float) -> str:
    names = sorted({k for r in cell.ok for k in _sub_phases(r)})
    medians = {k: cell.median(lambda r, k=k: _sub_phases(r).get(k, 0.0)) or 0.0 for k in names}
    if not medians or max(medians.values()) <= 0.0:
        return "–"
    name = max(medians, key=medians.get)
    return f"{name} {100.0 * medians[name] / total:.0f} %"


def _general_path(cell: Cell) -> str:
    ran = [bool((r.get("counters") or {}).get("general_path")) for r in cell.ok]
    return "yes" if all(ran) else "no" if not any(ran) else f"{sum(ran)} of {len(ran)} repeats"


def phase_table(ctx: Context, column: str) -> Table:
    """One row per case with ok runs of ``column`` (an ncsg evaluator) that carry phases."""
    rows = []
    for ref in ctx.cases:
        cell = ctx.cell(ref.spec, column)
        medians = {p: cell.median(lambda r, p=p: _phase(r, p)) for p in PHASES}
        if any(v is None for v in medians.values()):
            continue    # no ok repeat with phase timings
        total = sum(medians.values())
        if total <= 0.0:
            continue
        rows.append([ref.spec, cell.text("wall_s", flag_wrong=False)]
                    + [f"{100.0 * medians[p] / total:.0f}" for p in PHASES]
                    + [_general_path(cell), _largest_sub_phase(cell, total)])
    return Table(
        name="perf_phases", title=f"Where {column}'s time goes — every scene",
        columns=["Scene", f"{column} compute (s)"] + [f"{p} (%)" for p in PHASES]
                + ["General path", "Largest sub-phase"],
        rows=rows,
        caption=("Median seconds of each of ncsg's phases over its ok repeats, as a share of "
                 "their sum (octree: the broad phase; general: the general path, which runs "
                 "for coplanar overlaps and self-intersections instead of intersection "
                 "… output). Largest sub-phase: the largest median of the validation's and "
                 "the general path's sub-phase timers (counters validate_us_*, general_us_*), "
                 "as a share of the same sum."),
        empty_note="no ncsg runs with phase timings")
