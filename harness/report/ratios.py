"""Ratios between systems measured in one run: the quantities comparable across machines.

A ratio here is made of medians over ok repeats; a numerator that ran over the time limit
gives a lower bound (``"> 40×"``) from the record's ``timeout_s``; a failed side gives no
ratio and says why. A published ratio is made the same way from the paper's cells (TLE in
Sheng et al. is over 2,000 s).
"""
from __future__ import annotations

from typing import Callable, Sequence

from .aggregate import NOT_RUN, Cell, format_number
from .published import PaperValue

__all__ = ["format_ratio", "here_ratio", "paper_ratio"]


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


def here_ratio(num: Sequence[Cell], den: Sequence[Cell], num_label: str, den_label: str,
               key: str | Callable = "wall_s") -> str:
    """The ratio of two evaluators' medians, summed over the cells of each side.

    Parameters
    ----------
    num, den : sequence of Cell
        The numerator's and denominator's cells (one per case, or one per operation when
        a row sums union and intersection).
    num_label, den_label : str
        Evaluator names, used in the reason when there is no ratio.
    key : str or callable
        The quantity (``wall_s``, ``tris_out``...).
    """
    if not num or not den:
        return NOT_RUN
    n, n_bound, n_why = _sum_side(num, key)
    d, d_bound, d_why = _sum_side(den, key)
    if n is None and n_why == NOT_RUN or d is None and d_why == NOT_RUN:
        return NOT_RUN
    if d is None or d_bound:
        return f"n/a ({den_label}: {d_why or 'TLE'})"
    if n is None:
        return f"n/a ({num_label}: {n_why})"
    if d == 0:
        return "n/a (zero denominator)"
    return ("> " if n_bound else "") + format_ratio(n / d)


def paper_ratio(num: PaperValue | None, den: PaperValue | None) -> str:
    """The same ratio from two published cells."""
    if num is None or den is None or not num.text or not den.text:
        return NOT_RUN  # a blank published cell: not run (or not legible)
    if den.value is None or den.value == 0:
        return f"n/a ({den.text or 'blank'})"
    if num.value is not None:
        return format_ratio(num.value / den.value)
    if num.lower_bound is not None:
        return "> " + format_ratio(num.lower_bound / den.value)
    return f"n/a ({num.text or 'blank'})"
