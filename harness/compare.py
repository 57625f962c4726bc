"""Comparing two runs: is the new one faster, and is the difference real?

For each (case, evaluator) present in both runs, the **ratio of medians** new / base of one
metric over the repeats whose status is ``ok``, with a confidence interval from a seeded
bootstrap, and a verdict:

* ``slower`` when the whole interval lies above ``threshold`` (e.g. 1.05),
* ``faster`` when the whole interval lies below ``1 / threshold``,
* ``same`` when the interval meets ``[1 / threshold, threshold]``: the repeats do not show
  a change larger than the threshold (either there is none, or the noise hides it; the
  interval says which),
* ``few repeats`` when either side has fewer than :data:`MIN_REPEATS` ok repeats: no claim.

For ``--metric mem`` the words are ``more memory`` / ``less memory`` / ``same``.

The interval: each side's ok values are resampled with replacement (:data:`N_RESAMPLES`
times, independently), the ratio of the two resampled medians is taken each time, and the
central :data:`CONFIDENCE` share of those ratios is the interval (percentile bootstrap).
The random generator is seeded from :data:`SEED` and the row's case and evaluator, so the
same records always print the same interval, whatever else the files hold. Why not asv's
Mann–Whitney test: asv calls a difference significant at p < 0.002, and with 5 repeats a
side the smallest two-sided p-value the test can reach is 2 / C(10, 5) ≈ 0.008, so it can
never say "different" (asv then falls back to comparing 99 % intervals of the medians);
pyperf uses Student's t on means, which a single slow outlier repeat moves. The bootstrap
of the medians works with the 3–5 repeats csgbench takes, and its verdict needs the change
to exceed the threshold as well as the noise (asv's ``factor``, pyperf's ``--min-speed``).

The interval takes each side's repeats as independent draws, so an effect shared by all the
repeats of one side is invisible to it: measure the two commits in turns (A B, B A, … as
``evaluator/README.md`` does), not one after the other.

**Status changes** come first: a (case, evaluator) whose repeats' set of statuses differs
between the runs (ok → fail, tle → ok, ok → ok 4/5 + TLE 1/5). A status change is a
regression when the share of ok repeats dropped.

Everything here is a pure function of records (dicts as in :mod:`csgbench.harness.records`); the
rendering is in :mod:`csgbench.harness.compare_render`, the command in :mod:`csgbench.harness.cli`.
"""
from __future__ import annotations

import json
import math
import subprocess
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from csgbench.harness.records import end_to_end_s, read_records
from csgbench.harness.report.aggregate import Cell
from csgbench.harness.report.tables import status_text

__all__ = ["METRICS", "Metric", "CompareError", "Row", "StatusChange", "Comparison",
           "DEFAULT_THRESHOLD", "CONFIDENCE", "N_RESAMPLES", "SEED", "MIN_REPEATS",
           "bootstrap_ratio_interval", "verdict_of", "select_commit", "compare_records",
           "environment_warnings", "load_side", "compare_files", "cell_key"]

DEFAULT_THRESHOLD = 1.05
CONFIDENCE = 0.95
N_RESAMPLES = 10_000
SEED = 0
# Below this many ok repeats on either side no verdict is given: with 1 or 2 values the
# bootstrap interval only shows the values themselves, not the noise.
MIN_REPEATS = 3

# Verdicts (the internal words; times print faster / slower, memory less / more).
IMPROVED, REGRESSED, SAME, FEW = "improved", "regressed", "same", "few repeats"


class CompareError(Exception):
    """A user error (missing file, unknown commit, nothing to compare): one clear line."""


@dataclass(frozen=True)
class Metric:
    """What is compared: a value of each run record, and how the table names it."""
    key: str
    label: str          # says what the value is, in the header of every output
    unit: str
    value: Callable[[dict], float | None]
    improved: str
    regressed: str

    def words(self, verdict: str) -> str:
        return {IMPROVED: self.improved, REGRESSED: self.regressed}.get(verdict, verdict)


def _field(key: str) -> Callable[[dict], float | None]:
    def get(record: dict) -> float | None:
        v = record.get(key)
        return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None
    return get


METRICS = {
    "wall": Metric("wall", "compute only (wall_s)", "s", _field("wall_s"), "faster", "slower"),
    "e2e": Metric("e2e", "end to end (convert_s + wall_s)", "s", end_to_end_s,
                  "faster", "slower"),
    "mem": Metric("mem", "peak memory (peak_mem_mb)", "MB", _field("peak_mem_mb"),
                  "less memory", "more memory"),
}


# ---------------------------------------------------------------------------------------
# Statistics

def bootstrap_ratio_interval(base: Sequence[float], new: Sequence[float], seed: int,
                             confidence: float = CONFIDENCE,
                             n_resamples: int = N_RESAMPLES) -> tuple[float, float] | None:
    """Percentile bootstrap interval of median(new) / median(base).

    Each side is resampled with replacement on its own (the runs are independent; repeat i
    of one run has nothing to do with repeat i of the other). None when a resampled base
    median is not positive (no ratio to speak of).
    """
    b = np.asarray(base, dtype=float)
    n = np.asarray(new, dtype=float)
    rng = np.random.default_rng(seed)
    med_b = np.median(b[rng.integers(0, len(b), size=(n_resamples, len(b)))], axis=1)
    med_n = np.median(n[rng.integers(0, len(n), size=(n_resamples, len(n)))], axis=1)
    if np.any(med_b <= 0):
        return None
    ratios = med_n / med_b
    tail = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(ratios, [tail, 1.0 - tail])
    return float(lo), float(hi)


def verdict_of(interval: tuple[float, float] | None, threshold: float, n_base: int,
               n_new: int) -> str:
    """``regressed`` / ``improved`` when the interval lies wholly above ``threshold`` / below
    ``1 / threshold``, ``same`` when it meets ``[1 / threshold, threshold]``."""
    if n_base < MIN_REPEATS or n_new < MIN_REPEATS:
        return FEW
    if interval is None:
        return "n/a"
    lo, hi = interval
    if lo > threshold:
        return REGRESSED
    if hi < 1.0 / threshold:
        return IMPROVED
    return SAME


def _row_seed(spec: str, column: str, metric: str) -> int:
    """A seed of the row alone, so a row's interval does not depend on the other rows."""
    return SEED ^ zlib.crc32(f"{spec}\x00{column}\x00{metric}".encode())


# ---------------------------------------------------------------------------------------
# Grouping records

def _is_run(record: dict) -> bool:
    return (record.get("kind") or "run") == "run"


def cell_key(record: dict) -> tuple[str, str]:
    """(case spec, evaluator column): thread-count variants are compared only with
    themselves (``ncsg[t=1]``)."""
    column = str(record.get("evaluator"))
    t = record.get("threads_requested")
    if isinstance(t, (int, float)) and not (isinstance(t, float) and math.isnan(t)):
        column += f"[t={int(t)}]"
    return str(record.get("case_spec") or record.get("case")), column


def _group(records: Iterable[dict]) -> dict[tuple[str, str], Cell]:
    groups: dict[tuple[str, str], Cell] = {}
    for r in records:
        if _is_run(r):
            groups.setdefault(cell_key(r), Cell()).records.append(r)
    return groups


def _ok_share(cell: Cell) -> float:
    return len(cell.ok) / cell.n_repeats if cell.n_repeats else 0.0


# ---------------------------------------------------------------------------------------
# The comparison

@dataclass
class StatusChange:
    spec: str
    column: str
    base: str
    new: str
    regression: bool
    reason: str = ""     # the new run's messages, for repeats that did not succeed


@dataclass
class Row:
    """One (case, evaluator) present in both runs."""
    spec: str
    column: str
    n_base: int          # ok repeats with a value of the metric
    n_new: int
    base_median: float | None
    new_median: float | None
    ratio: float | None
    interval: tuple[float, float] | None
    verdict: str


@dataclass
class Comparison:
    metric: Metric
    threshold: float
    base_label: str
    new_label: str
    rows: list[Row] = field(default_factory=list)
    status_changes: list[StatusChange] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    only_base: list[tuple[str, str]] = field(default_factory=list)
    only_new: list[tuple[str, str]] = field(default_factory=list)

    def count(self, verdict: str) -> int:
        return sum(r.verdict == verdict for r in self.rows)

    @property
    def has_regression(self) -> bool:
        """A significant slowdown (or growth in memory) or fewer ok repeats somewhere."""
        return self.count(REGRESSED) > 0 or any(c.regression for c in self.status_changes)

    def summary(self) -> str:
        m = self.metric
        parts = [f"{self.count(REGRESSED)} {m.regressed}", f"{self.count(IMPROVED)} {m.improved}",
                 f"{self.count(SAME)} same"]
        for extra in (FEW, "n/a"):
            if self.count(extra):
                parts.append(f"{self.count(extra)} {extra}")
        n_reg = sum(c.regression for c in self.status_changes)
        parts.append(f"{len(self.status_changes)} status change"
                     f"{'' if len(self.status_changes) == 1 else 's'}"
                     + (f" ({n_reg} regression{'' if n_reg == 1 else 's'})" if n_reg else ""))
        return ", ".join(parts)


def compare_records(base: Iterable[dict], new: Iterable[dict], metric: str = "wall",
                    threshold: float = DEFAULT_THRESHOLD, evaluators: Sequence[str] | None = None,
                    base_label: str = "base", new_label: str = "new") -> Comparison:
    """Compare the run records of two runs.

    Parameters
    ----------
    base, new : iterable of dict
        Run records (other kinds are ignored).
    metric : {"wall", "e2e", "mem"}
        ``wall_s``, ``convert_s + wall_s`` or ``peak_mem_mb``.
    threshold : float
        The ratio (≥ 1) a change must exceed, with its whole interval, to count.
    evaluators : sequence of str, optional
        Only these evaluators (registry names; their thread variants included).
    """
    if metric not in METRICS:
        raise CompareError(f"unknown metric {metric!r} (choose from {', '.join(METRICS)})")
    if not (isinstance(threshold, (int, float)) and math.isfinite(threshold) and threshold >= 1):
        raise CompareError(f"--threshold must be a ratio of at least 1 (1.05 = 5 %), "
                           f"not {threshold}")
    m = METRICS[metric]
    base, new = list(base), list(new)
    cmp = Comparison(m, float(threshold), base_label, new_label,
                     warnings=environment_warnings(base, new))
    gb, gn = _group(base), _group(new)
    if evaluators:
        wanted = set(evaluators)
        present = {c.split("[", 1)[0] for _, c in list(gb) + list(gn)}
        unknown = sorted(wanted - present)
        if unknown:
            raise CompareError(f"no records of evaluator {', '.join(unknown)} in either run "
                               f"(present: {', '.join(sorted(present)) or 'none'})")
        keep = lambda key: key[1].split("[", 1)[0] in wanted  # noqa: E731
        gb = {k: v for k, v in gb.items() if keep(k)}
        gn = {k: v for k, v in gn.items() if keep(k)}
    common = [k for k in gb if k in gn]
    cmp.only_base = sorted(k for k in gb if k not in gn)
    cmp.only_new = sorted(k for k in gn if k not in gb)
    for key in sorted(common):
        cb, cn = gb[key], gn[key]
        if set(cb.status_counts) != set(cn.status_counts):
            cmp.status_changes.append(StatusChange(
                key[0], key[1], status_text(cb), status_text(cn),
                regression=_ok_share(cn) < _ok_share(cb), reason="; ".join(cn.reasons)))
        vb, vn = cb.values(m.value), cn.values(m.value)
        if not vb or not vn:
            if cb.ok and cn.ok:   # both succeeded but the value is not recorded
                cmp.rows.append(Row(key[0], key[1], len(vb), len(vn), None, None, None, None,
                                    "n/a"))
            continue
        mb, mn = float(np.median(vb)), float(np.median(vn))
        ratio = mn / mb if mb > 0 else None
        interval = (bootstrap_ratio_interval(vb, vn, _row_seed(key[0], key[1], metric))
                    if ratio is not None else None)
        cmp.rows.append(Row(key[0], key[1], len(vb), len(vn), mb, mn, ratio, interval,
                            verdict_of(interval, threshold, len(vb), len(vn))))
    return cmp


# ---------------------------------------------------------------------------------------
# Where the records come from

def _json(value) -> str:
    return json.dumps(value, sort_keys=True, default=str)


def _machine_text(m: dict) -> str:
    return (f"{m.get('host', '?')} ({m.get('cpu', '?')}, {m.get('n_cpus', '?')} CPUs, "
            f"{m.get('mem_gb', '?')} GB, {m.get('os', '?')}, Python {m.get('python', '?')})")


def _versions(records: list[dict]) -> dict[str, set[str]]:
    """Library -> versions, from ``libs`` and each evaluator's ``evaluator_version``."""
    out: dict[str, set[str]] = {}
    for r in records:
        libs = r.get("libs") if isinstance(r.get("libs"), dict) else {}
        for lib, ver in libs.items():
            out.setdefault(str(lib), set()).add(str(ver))
        ev, ver = r.get("evaluator"), r.get("evaluator_version")
        # an evaluator named after its library (manifold3d) is already in libs
        if isinstance(ev, str) and isinstance(ver, str) and ver and ev not in libs:
            out.setdefault(ev, set()).add(ver)
    return out


def environment_warnings(base: list[dict], new: list[dict]) -> list[str]:
    """One line each when the machines or library versions differ between the runs."""
    base = [r for r in base if _is_run(r)]
    new = [r for r in new if _is_run(r)]
    warnings = []
    mb = {_json(r["machine"]): r["machine"] for r in base if isinstance(r.get("machine"), dict)}
    mn = {_json(r["machine"]): r["machine"] for r in new if isinstance(r.get("machine"), dict)}
    if mb and mn and set(mb) != set(mn):
        warnings.append("machines differ: base on " + "; ".join(_machine_text(m) for m in mb.values())
                        + ", new on " + "; ".join(_machine_text(m) for m in mn.values())
                        + ": the ratios mix the machines with the code")
    vb, vn = _versions(base), _versions(new)
    diffs = [f"{lib} {', '.join(sorted(vb[lib]))} → {', '.join(sorted(vn[lib]))}"
             for lib in sorted(set(vb) & set(vn)) if vb[lib] != vn[lib]]
    if diffs:
        warnings.append("library versions differ: " + "; ".join(diffs))
    return warnings


def _commits(records: list[dict]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in records:
        c = r.get("git_commit")
        if isinstance(c, str) and c:
            out[c] = out.get(c, 0) + 1
    return out


def _resolve_ref(ref: str) -> str | None:
    """A git name (``main``, ``HEAD~1``) as the full commit, when the checkout knows it."""
    from csgbench.harness.machine import REPO_ROOT
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--verify", "--quiet",
                              f"{ref}^{{commit}}"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def select_commit(records: list[dict], commit: str, where: str) -> list[dict]:
    """The records of one commit: ``commit`` is a prefix of the records' ``git_commit``
    (``2e4d964``, or the full ``…-dirty``), or a git name the checkout resolves."""
    commits = _commits(records)
    listed = ", ".join(f"{c[:12]}{'-dirty' if c.endswith('-dirty') else ''} ({n} records)"
                       for c, n in commits.items()) or "none recorded"
    matches = [c for c in commits if c.startswith(commit)]
    if not matches:
        full = _resolve_ref(commit)
        matches = [c for c in commits if full and c.startswith(full)]
    if not matches:
        raise CompareError(f"no records of commit {commit!r} in {where} (commits there: {listed})")
    if len(matches) > 1:
        raise CompareError(f"commit {commit!r} matches several in {where}: "
                           + ", ".join(matches) + "; give more of it")
    return [r for r in records if r.get("git_commit") == matches[0]]


@dataclass
class Side:
    """The run records of one side, and what to call it."""
    records: list[dict]
    label: str


def load_side(path: str | Path, commit: str | None, role: str) -> Side:
    """Read a results file (all of it, or one commit's records)."""
    path = Path(path)
    if not path.is_file():
        raise CompareError(f"{role} results file not found: {path}")
    records = [r for r in read_records(path) if _is_run(r)]
    if not records:
        raise CompareError(f"no run records in {role} results file {path}")
    if commit:
        records = select_commit(records, commit, str(path))
    commits = _commits(records)
    label = f"{path}"
    if len(commits) == 1:
        label += f" @ {next(iter(commits))[:12]}"
    stamps = sorted(str(r["timestamp"]) for r in records if r.get("timestamp"))
    label += f" ({len(records)} records"
    when = [t[:16].replace("T", " ") for t in (stamps[:1] + stamps[-1:])]
    label += f", {when[0]} – {when[1]} UTC)" if stamps else ")"
    return Side(records, label)


def compare_files(paths: Sequence[str | Path], base_commit: str | None = None,
                  new_commit: str | None = None, **kwargs) -> Comparison:
    """Compare BASE and NEW results files, or two commits of one file.

    ``kwargs`` go to :func:`compare_records` (metric, threshold, evaluators).
    """
    if len(paths) == 1:
        if not (base_commit and new_commit):
            raise CompareError("one results file: give --base-commit and --new-commit to split "
                               "it, or give two files (BASE.jsonl NEW.jsonl)")
        paths = [paths[0], paths[0]]
    if len(paths) != 2:
        raise CompareError(f"give BASE.jsonl NEW.jsonl (or one file with --base-commit and "
                           f"--new-commit), not {len(paths)} files")
    base = load_side(paths[0], base_commit, "base")
    new = load_side(paths[1], new_commit, "new")
    cmp = compare_records(base.records, new.records, base_label=base.label,
                          new_label=new.label, **kwargs)
    for side, role, flag in ((base, "base", "--base-commit"), (new, "new", "--new-commit")):
        commits = _commits(side.records)
        if len(commits) > 1:
            cmp.warnings.append(f"the {role} records come from {len(commits)} commits ("
                                + ", ".join(f"{c[:12]}: {n}" for c, n in commits.items())
                                + f"): give {flag} to pick one")
    if not cmp.rows and not cmp.status_changes:
        raise CompareError("nothing to compare: no (case, evaluator) has records in both runs"
                           f" ({len(cmp.only_base)} only in base, {len(cmp.only_new)} only in new)")
    return cmp
