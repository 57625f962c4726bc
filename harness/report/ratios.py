"""Ratios between systems measured in one run: the quantities comparable across machines.

A ratio here is made of medians over ok repeats; a numerator that ran over the time limit
gives a lower bound (``"> 40×"``) from the record's ``timeout_s``; a failed side gives no
ratio and says why. A published ratio is made the same way from the paper's cells (TLE in
Sheng et al. is over 2,000 s).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from csgbench.harness.records import end_to_end_s

from .aggregate import NOT_RUN, Cell, format_number
from .published import PaperValue

__all__ = ["format_ratio", "here_ratio", "paper_ratio", "Ratio", "here_ratio_of",
           "paper_ratio_of", "apart_factor", "DISAGREEMENT_FACTOR", "COMPUTE_ONLY", "END_TO_END",
           "TIME_KEYS", "here_time_ratios", "disagreement_note", "ratio_headers",
           "ratio_cells", "disagreement_column_note"]

# A ratio here that differs from the paper's by more than this factor (either way) is
# pointed out in its row.
DISAGREEMENT_FACTOR = 2.0


@dataclass(frozen=True)
class Ratio:
    """A ratio as shown (``text``) and as a number: the value, or its lower bound when
    ``bound`` (a TLE numerator); ``value`` None when there is no ratio."""
    text: str
    value: float | None = None
    bound: bool = False


def format_ratio(value: float) -> str:
    """``18.5×``: 3 significant digits, integers from 100 up."""
    return format_number(value) + "×"


def _sum_side(cells: Sequence[Cell], key: str | Callable) -> tuple[float | None, bool, str]:
    """Sum of the medians of cells; (value, is_lower_bound, reason when no value)."""
    total, bound = 0.0, False
    for cell in cells:
        if cell.n_repeats == 0:
            return None, False, NOT_RUN
        median = cell.median(key)
        if median is not None:
            total += median
            continue
        timeout = cell.timeout()
        if timeout is not None and set(cell.failed_statuses) == {"tle"}:
            total += timeout
            bound = True
            continue
        return None, False, cell.failure_text() or "n/a"
    return total, bound, ""


def here_ratio_of(num: Sequence[Cell], den: Sequence[Cell], num_label: str, den_label: str,
                  key: str | Callable = "wall_s") -> Ratio:
    """The ratio of two evaluators' medians, summed over the cells of each side.

    Parameters
    ----------
    num, den : sequence of Cell
        The numerator's and denominator's cells (one per case, or one per operation when
        a row sums union and intersection).
    num_label, den_label : str
        Evaluator names, used in the reason when there is no ratio.
    key : str or callable
        The quantity (``wall_s``, ``tris_out``, :func:`csgbench.harness.records.end_to_end_s`...).
    """
    if not num or not den:
        return Ratio(NOT_RUN)
    n, n_bound, n_why = _sum_side(num, key)
    d, d_bound, d_why = _sum_side(den, key)
    if n is None and n_why == NOT_RUN or d is None and d_why == NOT_RUN:
        return Ratio(NOT_RUN)
    if d is None or d_bound:
        return Ratio(f"n/a ({den_label}: {d_why or 'TLE'})")
    if n is None:
        return Ratio(f"n/a ({num_label}: {n_why})")
    if d == 0:
        return Ratio("n/a (zero denominator)")
    return Ratio(("> " if n_bound else "") + format_ratio(n / d), n / d, n_bound)


def here_ratio(num: Sequence[Cell], den: Sequence[Cell], num_label: str, den_label: str,
               key: str | Callable = "wall_s") -> str:
    """The text of :func:`here_ratio_of`."""
    return here_ratio_of(num, den, num_label, den_label, key).text


def paper_ratio_of(num: PaperValue | None, den: PaperValue | None) -> Ratio:
    """The same ratio from two published cells."""
    if num is None or den is None or not num.text or not den.text:
        return Ratio(NOT_RUN)  # a blank published cell: not run (or not legible)
    if den.value is None or den.value == 0:
        return Ratio(f"n/a ({den.text or 'blank'})")
    if num.value is not None:
        return Ratio(format_ratio(num.value / den.value), num.value / den.value)
    if num.lower_bound is not None:
        r = num.lower_bound / den.value
        return Ratio("> " + format_ratio(r), r, bound=True)
    return Ratio(f"n/a ({num.text or 'blank'})")


def paper_ratio(num: PaperValue | None, den: PaperValue | None) -> str:
    """The text of :func:`paper_ratio_of`."""
    return paper_ratio_of(num, den).text


def apart_factor(paper: Ratio, here: Ratio) -> float | None:
    """How many times larger one ratio is than the other, when that is certain: both
    values, or a lower bound already more than the other value; else None."""
    p, h = paper.value, here.value
    if p is None or h is None or p <= 0 or h <= 0 or (paper.bound and here.bound):
        return None
    if paper.bound:                 # paper >= p: certain only if here is below p
        return p / h if h < p else None
    if here.bound:
        return h / p if p < h else None
    return max(p / h, h / p)


# What a time ratio here is made of: the evaluation alone, or with the conversion.
COMPUTE_ONLY, END_TO_END = "compute only", "end to end"
TIME_KEYS: dict[str, str | Callable] = {COMPUTE_ONLY: "wall_s", END_TO_END: end_to_end_s}


def here_time_ratios(num: Sequence[Cell], den: Sequence[Cell], num_label: str,
                     den_label: str) -> dict[str, Ratio]:
    """The time ratio compute only (``wall_s``) and end to end (``convert_s + wall_s``)."""
    return {what: here_ratio_of(num, den, num_label, den_label, key)
            for what, key in TIME_KEYS.items()}


def disagreement_note(label: str, paper: Ratio, here: dict[str, Ratio]) -> str:
    """``""``, or what says that a ratio here is over :data:`DISAGREEMENT_FACTOR` times the
    paper's or under its inverse (``"cgal-nef / ncsg: 3.1× below the paper (compute only)"``)."""
    parts = []
    for what, ratio in here.items():
        k = apart_factor(paper, ratio)
        if k is not None and k > DISAGREEMENT_FACTOR:
            side = "below" if ratio.value < paper.value else "above"
            parts.append(f"{format_number(k)}× {side} the paper ({what})")
    return f"{label}: " + ", ".join(parts) if parts else ""


def ratio_headers(paper_header: str, num_label: str, den_label: str) -> list[str]:
    """The headers of :func:`ratio_cells`: the paper's ratio, then ours both ways."""
    return [paper_header] + [f"{num_label} / {den_label} (here, {what})" for what in TIME_KEYS]


def ratio_cells(paper: Ratio, num: Sequence[Cell], den: Sequence[Cell], num_label: str,
                den_label: str) -> tuple[list[str], str]:
    """The paper's ratio and ours compute only and end to end, as cells, and the row's
    note when ours differs from the paper's by over :data:`DISAGREEMENT_FACTOR`."""
    here = here_time_ratios(num, den, num_label, den_label)
    return ([paper.text] + [r.text for r in here.values()],
            disagreement_note(f"{num_label} / {den_label}", paper, here))


def disagreement_column_note() -> str:
    """The footnote of the column that holds :func:`disagreement_note`."""
    return (f"Paper vs here: where a ratio here is over {DISAGREEMENT_FACTOR:g}× the paper's "
            f"or under 1/{DISAGREEMENT_FACTOR:g} of it (certain differences only: a TLE "
            "bound counts when it already exceeds the other value).")
