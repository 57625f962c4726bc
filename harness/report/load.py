"""Reading results files into the two frames a report is built from: runs and identity tests.

Each record keeps the folder of the file it came from (``results_dir``) so that its
``mesh_path`` (relative to the results file) can be resolved.
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from csgbench.harness.records import read_records

from .style import evaluator_order

__all__ = ["ReportData", "load_results", "parse_case_spec"]

_INT_RE = re.compile(r"^[+-]?\d+$")
_FLOAT_RE = re.compile(r"^[+-]?(\d+\.\d*|\.\d+|\d+)([eE][+-]?\d+)?$")


@dataclass
class ReportData:
    """The records of the results files.

    Attributes
    ----------
    runs : pandas.DataFrame
        One row per run record (``kind`` ``"run"`` or absent), with the added columns
        ``results_dir`` (folder of its file), ``source`` (the file) and ``column`` (the
        evaluator's column label in tables: its name, with ``[t=N]`` appended when the
        results hold runs of that evaluator with several requested thread counts).
    identities : pandas.DataFrame
        One row per identity-test record (``kind`` ``"identity"``).
    sources : list of Path
        The results files read.
    n_records : dict
        Records read per file.
    """
    runs: pd.DataFrame
    identities: pd.DataFrame
    sources: list[Path]
    n_records: dict[str, int] = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        """Evaluator column labels of the run records, in registry order."""
        if self.runs.empty:
            return []
        return evaluator_order(self.runs["column"].dropna().unique())

    @property
    def identity_evaluators(self) -> list[str]:
        if self.identities.empty or "evaluator" not in self.identities:
            return []
        return evaluator_order(self.identities["evaluator"].dropna().unique())

    @property
    def all_records(self) -> pd.DataFrame:
        return pd.concat([self.runs, self.identities], ignore_index=True, sort=False)


def _convert_scalar(text: str) -> Any:
    if _INT_RE.match(text):
        return int(text)
    if _FLOAT_RE.match(text):
        return float(text)
    return text


def parse_case_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """Case name and parameters of a spec (``"ring_spheres:n=20,op=union"``).

    Numbers are converted; commas inside parentheses or quotes do not split.

    Parameters
    ----------
    spec : str
        The case spec.

    Returns
    -------
    tuple of (str, dict)
    """
    from csgbench.harness.case_spec import parse_spec
    name, given = parse_spec(str(spec))
    return name, {k: _convert_scalar(v) for k, v in given.items()}


def _complete_run(rec: dict) -> dict:
    """Fill ``case`` and ``params`` from ``case_spec`` where a record lacks them."""
    spec = rec.get("case_spec")
    if spec is None and rec.get("case") is not None:
        rec["case_spec"] = spec = rec["case"]
    if spec is not None:
        name, params = parse_case_spec(spec)
        if not rec.get("case"):
            rec["case"] = name
        if not isinstance(rec.get("params"), dict):
            rec["params"] = params
    return rec


def _add_columns(runs: pd.DataFrame) -> pd.DataFrame:
    """The evaluator column label: thread variants get their own column."""
    if runs.empty:
        runs["column"] = pd.Series(dtype=object)
        return runs
    if "threads_requested" not in runs:
        runs["threads_requested"] = None
    labels = runs["evaluator"].astype(object).copy()
    for name, grp in runs.groupby("evaluator", dropna=True):
        requested = grp["threads_requested"].dropna().unique()
        if len(requested) > 1 or (len(requested) == 1 and grp["threads_requested"].isna().any()):
            for idx, t in grp["threads_requested"].items():
                labels[idx] = f"{name}[t={int(t)}]" if pd.notna(t) else f"{name}[t=default]"
    runs["column"] = labels
    return runs


def load_results(paths: Iterable[str | os.PathLike]) -> ReportData:
    """Read results files (JSON Lines) into run and identity frames.

    Parameters
    ----------
    paths : iterable of path-like
        Results files; a missing file is recorded with 0 records.

    Returns
    -------
    ReportData
    """
    runs, identities, sources, counts = [], [], [], {}
    for p in paths:
        p = Path(p).resolve()
        sources.append(p)
        n = 0
        for rec in read_records(p):
            n += 1
            rec = dict(rec)
            rec["results_dir"] = str(p.parent)
            rec["source"] = str(p)
            kind = rec.get("kind", "run") or "run"
            if kind == "identity":
                identities.append(rec)
            elif kind == "run":
                runs.append(_complete_run(rec))
        counts[str(p)] = n
    # a crashed run rerun by --retry-failed is replaced by its retry
    retried = {r.get("retry_of") for r in runs} - {None}
    runs = [r for r in runs if r.get("run_id") not in retried]
    run_frame = pd.DataFrame.from_records(runs) if runs else pd.DataFrame(
        columns=["case", "case_spec", "params", "evaluator", "repeat", "status"])
    run_frame = run_frame.astype(object)
    run_frame = _add_columns(run_frame)
    id_frame = pd.DataFrame.from_records(identities).astype(object) if identities else \
        pd.DataFrame(columns=["law", "family", "evaluator", "verdict"])
    return ReportData(run_frame, id_frame, sources, counts)


def json_key(value: Any) -> str:
    """A hashable, stable text of a JSON value (dicts compared by content)."""
    return json.dumps(value, sort_keys=True, default=str)
