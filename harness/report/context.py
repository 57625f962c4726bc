"""What every table builder reads: the records grouped into cells, and the cases in order."""
from __future__ import annotations

from collections.abc import Iterator

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from .aggregate import Cell, aggregate_runs
from .load import ReportData
from .style import base_evaluator

__all__ = ["Context", "CaseRef"]


@dataclass(frozen=True)
class CaseRef:
    """One case spec of the results, with its parsed name and parameters."""
    spec: str
    case: str
    params: dict = field(default_factory=dict, hash=False, compare=False)

    def param(self, key: str, default: Any = None) -> Any:
        return (self.params or {}).get(key, default)


def _sort_key(ref: CaseRef) -> tuple:
    items = []
    for k, v in sorted((ref.params or {}).items()):
        items.append((k, 0, v, "") if isinstance(v, (int, float)) else (k, 1, 0, str(v)))
    return (ref.case, items, ref.spec)


@dataclass
class Context:
    """The report's data, grouped once.

    Attributes
    ----------
    data : ReportData
    cells : dict
        ``(case_spec, column) -> Cell`` of the run records.
    """
    data: ReportData
    cells: dict[tuple[str, str], Cell] = field(default_factory=dict)

    @classmethod
    def from_data(cls, data: ReportData) -> "Context":
        return cls(data, aggregate_runs(data.runs))

    @property
    def columns(self) -> list[str]:
        """Evaluator columns of the run tables, in registry order."""
        return self.data.columns

    @cached_property
    def cases(self) -> list[CaseRef]:
        """Every case spec of the run records, sorted by case name then parameters."""
        refs: dict[str, CaseRef] = {}
        for cell in self.cells.values():
            rec = cell.records[0]
            spec = str(rec.get("case_spec"))
            if spec not in refs:
                params = rec.get("params") if isinstance(rec.get("params"), dict) else {}
                refs[spec] = CaseRef(spec, str(rec.get("case")), params)
        return sorted(refs.values(), key=_sort_key)

    def cases_named(self, *names: str) -> list[CaseRef]:
        return [c for c in self.cases if c.case in names]

    def cell(self, spec: str, column: str) -> Cell:
        """The repeats of ``column`` on ``spec`` (an empty cell: not run)."""
        return self.cells.get((spec, column), Cell())

    def run_cells(self) -> Iterator[tuple[CaseRef, str, Cell]]:
        """(case, column, cell) for every column that ran on a case, cases in report order."""
        for ref in self.cases:
            for col in self.columns:
                cell = self.cell(ref.spec, col)
                if cell.n_repeats:
                    yield ref, col, cell

    def ncsg_columns(self) -> list[str]:
        return [c for c in self.columns if base_evaluator(c) == "ncsg"]

    def columns_of(self, evaluator: str) -> list[str]:
        """The columns of a registry evaluator (one, or one per thread count)."""
        return [c for c in self.columns if base_evaluator(c) == evaluator]

    def case_fact(self, spec: str, key: str) -> Any:
        """A fact of the case that any of its records holds (faces, primitives)."""
        for column in self.columns:
            value = self.cell(spec, column).first(key)
            if value is not None:
                return value
        return None
