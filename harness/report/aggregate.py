"""Repeats of one (case, evaluator) reduced to what a table cell shows, with the marks.

A cell shows the median over the repeats whose status is ``ok``; the other repeats show as
their mark (``TLE``, ``MLE``, ``Fail``, ...), beside the median when some repeats succeeded
(``"12.3 (TLE 1/3)"``), alone when none did. Nothing is filled in: a case an evaluator did
not run is ``—``, a quantity an ok run did not record is ``n/a``.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd

__all__ = ["MARKS", "NOT_RUN", "NOT_MEASURED", "WRONG_MARK", "WRONG_RESULT_TOLERANCE",
           "Cell", "aggregate_runs", "format_number", "format_count", "mark_of",
           "is_wrong_result"]

# Marks as in the papers (Sheng et al. 2018 Table 1): TLE over the time limit, MLE out of
# memory, Fail no or a wrong result.
MARKS = {
    "tle": "TLE",
    "mle": "MLE",
    "fail": "Fail",
    "unsupported": "unsupported",
    "invalid_input": "invalid input",
    "unavailable": "unavailable",
    "skipped": "skipped",
}
NOT_RUN = "—"           # no record of this evaluator on this case
NOT_MEASURED = "n/a"    # the run succeeded but did not record this quantity
WRONG_MARK = "‡"        # ok, but the result differs from the reference
# An ok result whose relative Hausdorff distance or relative volume difference to the
# reference exceeds this is flagged with WRONG_MARK (its number is still shown).
WRONG_RESULT_TOLERANCE = 1e-3
# Order in which marks are listed when the repeats failed in different ways.
_MARK_ORDER = ("tle", "mle", "fail", "invalid_input", "unsupported", "unavailable", "skipped")


def mark_of(status: str) -> str:
    """The table mark of a status other than ok."""
    return MARKS.get(status, str(status))


def _finite(values) -> list[float]:
    out = []
    for v in values:
        try:
            f = float(v)
        except (TypeError, ValueError):
            continue
        if math.isfinite(f):
            out.append(f)
    return out


def format_number(value: float | None) -> str:
    """A measured value with 3 significant digits (integers from 100 up).

    Parameters
    ----------
    value : float or None

    Returns
    -------
    str
        ``"1350"``, ``"49.9"``, ``"0.328"``, ``"1.2e-05"``; ``"n/a"`` for None.
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return NOT_MEASURED
    v = float(value)
    if v == 0:
        return "0"
    if abs(v) >= 100:
        return f"{v:.0f}"
    if abs(v) >= 1e-3:
        return f"{v:.3g}"
    return f"{v:.2e}".replace("e-0", "e-")


def format_count(value: float | None) -> str:
    """An integer count (triangles, faces)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return NOT_MEASURED
    return f"{int(round(float(value)))}"


def is_wrong_result(record: dict | pd.Series) -> bool:
    """Whether an ok run's result differs from the reference beyond the tolerance."""
    for key in ("hausdorff_rel", "volume_rel_diff"):
        vals = _finite([record.get(key)])
        if vals and vals[0] > WRONG_RESULT_TOLERANCE:
            return True
    return False


@dataclass
class Cell:
    """The repeats of one evaluator on one case.

    Attributes
    ----------
    records : list of dict
        The run records (all repeats, all statuses).
    """
    records: list[dict] = field(default_factory=list)

    @property
    def n_repeats(self) -> int:
        return len(self.records)

    @property
    def ok(self) -> list[dict]:
        return [r for r in self.records if r.get("status") == "ok"]

    @property
    def status_counts(self) -> Counter:
        return Counter(str(r.get("status")) for r in self.records)

    @property
    def failed_statuses(self) -> list[str]:
        counts = self.status_counts
        known = [s for s in _MARK_ORDER if counts.get(s)]
        other = sorted(s for s in counts if s != "ok" and s not in _MARK_ORDER)
        return known + other

    @property
    def reasons(self) -> list[str]:
        """Distinct messages of the repeats that did not succeed."""
        seen: list[str] = []
        for r in self.records:
            if r.get("status") != "ok" and r.get("error") and str(r["error"]) not in seen:
                seen.append(str(r["error"]))
        return seen

    @property
    def wrong(self) -> bool:
        return any(is_wrong_result(r) for r in self.ok)

    def values(self, key: str | Callable[[dict], Any]) -> list[float]:
        """Finite values of a key (or of a function of the record) over the ok repeats."""
        get = key if callable(key) else (lambda r: r.get(key))
        return _finite(get(r) for r in self.ok)

    def median(self, key: str | Callable[[dict], Any]) -> float | None:
        vals = self.values(key)
        return float(np.median(vals)) if vals else None

    def minimum(self, key: str | Callable[[dict], Any]) -> float | None:
        vals = self.values(key)
        return float(min(vals)) if vals else None

    def maximum(self, key: str | Callable[[dict], Any]) -> float | None:
        vals = self.values(key)
        return float(max(vals)) if vals else None

    def first(self, key: str) -> Any:
        """The first non-missing value of a key over all repeats (case facts)."""
        for r in self.records:
            v = r.get(key)
            if v is not None and not (isinstance(v, float) and math.isnan(v)):
                return v
        return None

    def timeout(self) -> float | None:
        """The time limit of the repeats that ran over it."""
        vals = _finite(r.get("timeout_s") for r in self.records if r.get("status") == "tle")
        return max(vals) if vals else None

    def failure_text(self) -> str:
        """Marks of the failed repeats: ``"TLE"`` when all did, ``"TLE 1/3"`` when some."""
        counts = self.status_counts
        n = self.n_repeats
        parts = []
        for s in self.failed_statuses:
            mark = mark_of(s)
            parts.append(mark if counts[s] == n else f"{mark} {counts[s]}/{n}")
        return ", ".join(parts)

    def text(self, key: str | Callable[[dict], Any], fmt: Callable[[float | None], str] = format_number,
             flag_wrong: bool = True) -> str:
        """What a table cell shows for the median of ``key``.

        Parameters
        ----------
        key : str or callable
            Record key, or a function of a record giving the value.
        fmt : callable
            Formats the median.
        flag_wrong : bool
            Append :data:`WRONG_MARK` when an ok result differs from the reference.
        """
        if self.n_repeats == 0:
            return NOT_RUN
        if not self.ok:
            return self.failure_text()
        value = fmt(self.median(key))
        if flag_wrong and self.wrong:
            value += WRONG_MARK
        if len(self.ok) < self.n_repeats:
            value += f" ({self.failure_text()})"
        return value


def aggregate_runs(runs: pd.DataFrame) -> dict[tuple[str, str], Cell]:
    """Group run records by (case_spec, column).

    Parameters
    ----------
    runs : pandas.DataFrame
        Run records with a ``column`` label (see :func:`csgbench.harness.report.load.load_results`).

    Returns
    -------
    dict
        ``(case_spec, column) -> Cell``.
    """
    cells: dict[tuple[str, str], Cell] = {}
    if runs.empty:
        return cells
    for rec in runs.to_dict("records"):
        rec = {k: (None if (isinstance(v, float) and math.isnan(v)) else v) for k, v in rec.items()}
        key = (str(rec.get("case_spec")), str(rec.get("column") or rec.get("evaluator")))
        cells.setdefault(key, Cell()).records.append(rec)
    for cell in cells.values():
        cell.records.sort(key=lambda r: (r.get("repeat") is None, r.get("repeat") or 0))
    return cells
