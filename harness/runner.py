"""Benchmark sweeps: every (case, evaluator, repeat) in its own fresh worker process.

The task definition (:class:`BenchTasks`) of the one sweep engine, :mod:`csgbench.harness.sweep`,
which writes the records as runs end and skips, with ``resume=True``, the runs already in
the file. An ok run is compared with the case's reference, computed once (the first exact
baseline that succeeds, fastest for the input first, under its own ``reference_timeout_s``,
see :mod:`csgbench.harness.reference`) after the exact baselines' runs of the case that have started:
when one of them gave an ok run, that run's mesh *is* the reference. A sweep killed while a
case's reference is computed has not yet written the runs waiting for it: ``--resume`` runs
them again.
"""
from __future__ import annotations

import functools
import hashlib
import logging
import os
import shutil
import threading
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from .measure import exact_self_intersection_test
from .records import RUN_FIELDS, is_crash, run_key
from .reference import REFERENCE_ORDER, ReferenceStore, case_slug
from .selection import UsageError, select_evaluators
from .sweep import Call, Sweep, SweepOptions, TaskDefinition, interleave, say

__all__ = ["RunSettings", "Task", "BenchTasks", "run_sweep", "canonical_case_spec"]

log = logging.getLogger("csgbench")


@dataclass
class RunSettings:
    """How to run a sweep (the CLI's options)."""
    out: Path
    repeat: int = 1
    timeout_s: float | None = 600.0
    mem_limit_mb: float | None = None
    jobs: int = 1
    threads: int | None = None          # passed to evaluators that take a thread count
    cpus: list[int] | None = None       # CPU affinity of every worker (None: all)
    warmup: int = 1
    # Once the repeats of one (case, evaluator) have spent this many evaluation seconds, no
    # further repeat is started (at least one always runs). None: always `repeat` repeats.
    repeat_budget_s: float | None = None
    reference_timeout_s: float | None = None  # per reference run (None: timeout_s)
    resume: bool = False
    retry_failed: bool = False          # with resume: rerun runs that failed by a crash
    keep_meshes: str = "first"          # "first" repeat, "all" or "none"
    reference: bool = True              # compute Hausdorff against a reference
    executor: str = "local"
    scheduler: str | None = None
    extra_fields: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Task:
    case_spec: str
    evaluator: str
    repeat: int


def canonical_case_spec(spec: str) -> str:
    """The spec with every parameter resolved to its value (defaults filled in), or
    :class:`UsageError` naming the defect (unknown case or parameter, bad value or tree text,
    a missing file)."""
    from csgbench.cases import CASES, parse_spec
    from csgbench.cases.registry import format_spec
    try:
        name, given = parse_spec(spec)
        if name not in CASES:
            raise UsageError(f"unknown case {name!r}; known: {', '.join(CASES)}")
        return format_spec(name, CASES[name].resolve(given))
    except UsageError:
        raise
    except (ValueError, KeyError) as exc:
        msg = str(exc.args[0]) if exc.args else type(exc).__name__
        raise UsageError(msg if msg.startswith("case ") else f"case {spec!r}: {msg}") from None


class BenchTasks(TaskDefinition):
    """The benchmark sweep's tasks: one timed run of (case, evaluator, repeat) each, in a
    fresh worker, then (for an ok run) its distances to the case's reference."""
    kind = "run"
    fields = RUN_FIELDS
    unit = "run"
    desc = "csgbench"

    def __init__(self, settings: RunSettings, inputs_hash: dict[str, str | None]) -> None:
        self.s = settings
        self.out = Path(settings.out)
        stem = self.out.with_suffix("")
        self.mesh_dir = Path(f"{stem}.meshes")
        self.refs = ReferenceStore(f"{stem}.refs")
        self.case_locks: dict[str, threading.Lock] = {}
        self.case_info: dict[str, dict] = {}
        self.ref_offers: dict[str, dict[str, str]] = {}  # case -> exact evaluator -> its mesh
        # case -> exact evaluators' runs being measured: a reference waits for them (one of
        # them may offer its mesh), so that it is the same however the runs interleave
        self.measuring: dict[str, int] = {}
        self.measured = threading.Condition()
        # case spec -> inputs_sha256: records made on other file contents are not this run's
        self.inputs_hash: dict[str, str | None] = dict(inputs_hash)
        self.retry_of: dict[tuple, str | None] = {}
        # evaluation seconds spent per (case, evaluator), for the repeat budget
        self.spent: dict[tuple[str, str], float] = {}
        # (case, evaluator) pairs whose outcome will not change with another repeat
        # (time or memory limit hit, unsupported, unavailable, skipped, invalid input).
        self.settled: dict[tuple[str, str], str] = {}
        self.sweep: Sweep | None = None

    # -- the engine's hooks
    def key(self, item) -> tuple:
        """:func:`csgbench.harness.records.run_key` of a task's record, or of a record."""
        if isinstance(item, Task):
            return ("run", item.case_spec, item.evaluator, item.repeat, self.s.threads,
                    self.inputs_hash.get(item.case_spec))
        return run_key(item)

    def resume(self, old: list[dict]) -> set:
        old = [r for r in old if r.get("inputs_sha256") == self.inputs_hash.get(r.get("case_spec"))]
        # a run whose worker crashed or was lost says nothing of the evaluator: --retry-failed
        # runs it again, and its new record names the one it replaces
        self.retry_of = {run_key(r): r.get("run_id") for r in old
                         if self.s.retry_failed and is_crash(r)}
        old = [r for r in old if run_key(r) not in self.retry_of]
        for r in old:
            if isinstance(r.get("wall_s"), (int, float)):
                pair = (r.get("case_spec"), r.get("evaluator"))
                self.spent[pair] = self.spent.get(pair, 0.0) + r["wall_s"]
            if r.get("status") in _SETTLED:
                self.settled[(r.get("case_spec"), r.get("evaluator"))] = r["status"]
        return {run_key(r) for r in old}

    def batches(self, todo: list) -> list[list]:
        # round-robin over cases, so that several cases' references are computed at once
        return [[t] for t in interleave(todo, lambda t: t.case_spec)]

    def postfix(self, rec: dict) -> str:
        wall = rec.get("wall_s")
        return (f"{rec['evaluator']} {rec['case_spec'][:40]} {rec['status']}"
                + (f" {wall:.3g}s" if isinstance(wall, float) else ""))

    def run_task(self, t: Task, sweep: Sweep) -> dict | None:
        """The timed run of ``t``, compared with the case's reference; None when not run."""
        self.sweep = sweep
        pair = (t.case_spec, t.evaluator)
        budget = self.s.repeat_budget_s
        over = budget is not None and t.repeat > 0 and self.spent.get(pair, 0.0) >= budget
        if pair in self.settled or over:
            why = self.settled.get(pair) or f"repeat budget of {budget:g} s spent"
            log.info("not repeating %s on %s: %s", t.evaluator, t.case_spec, why)
            return None
        mesh = self.mesh_path(t)
        exact = t.evaluator in REFERENCE_ORDER
        if exact:
            with self.measured:
                self.measuring[t.case_spec] = self.measuring.get(t.case_spec, 0) + 1
        try:
            measured = self.measure(t, mesh)
            self.offer_reference(t, measured, mesh)
        finally:
            if exact:
                with self.measured:
                    self.measuring[t.case_spec] -= 1
                    self.measured.notify_all()
        if measured.get("status") in _SETTLED:
            self.settled[pair] = measured["status"]
        if measured.get("status") == "ok" and self.s.reference:
            ref = self.reference(t.case_spec)
            if ref.get("mesh"):
                measured["reference"] = ref.get("evaluator")
                if ref.get("evaluator") == t.evaluator and t.repeat == 0:
                    measured.update(hausdorff=0.0, hausdorff_rel=0.0, volume_rel_diff=0.0)
                else:
                    measured.update(self.compare(mesh, ref["mesh"]))
        if measured.get("status") == "ok":
            measured.update(exact_result_check(t.case_spec, mesh))
        return self.record(t, measured)

    # -- records
    def record(self, t: Task, measured: dict) -> dict:
        rec = {"kind": "run", "run_id": uuid.uuid4().hex[:12], "case": t.case_spec.split(":")[0],
               "case_spec": t.case_spec, "evaluator": t.evaluator, "repeat": t.repeat,
               "timeout_s": self.s.timeout_s, "mem_limit_mb": self.s.mem_limit_mb,
               "inputs_sha256": self.inputs_hash.get(t.case_spec),
               "retry_of": self.retry_of.get(self.key(t))}
        info = self.case_info.get(t.case_spec, {})
        for k in ("params", "n_primitives", "faces_total", "faces_min", "faces_max", "tree"):
            rec[k] = info.get(k)
        rec.update(measured)
        rec["tris_in"] = rec.get("faces_total")
        mesh = rec.pop("mesh_file", None)
        where = rec.pop("_where", None) or {}  # host, worker, ... of a Dask worker
        rec["mesh_path"] = os.path.relpath(mesh, self.out.parent) if mesh else None
        rec.update(self.s.extra_fields)
        rec.update(where)
        return rec

    # -- one isolated evaluation
    def compare(self, mesh: str | None, reference_mesh: str) -> dict:
        """:func:`csgbench.harness.metrics.compare_files` of the output and the reference, in a worker
        of its own. Only runs whose output mesh is kept are compared (``keep_meshes``)."""
        if not mesh:
            return {"hausdorff_note": "output mesh not kept (keep_meshes); not compared"}
        done = self.sweep.call(Call("csgbench.harness.metrics:compare_files",
                                    {"mesh": mesh, "reference_mesh": reference_mesh},
                                    timeout_s=max(300.0, self.s.timeout_s or 0.0),
                                    mem_limit_mb=self.s.mem_limit_mb,
                                    in_files=("mesh", "reference_mesh")))
        out = done.isolated()
        if out.status != "ok":
            return {"hausdorff_note": f"comparison {out.status}: {out.error}"}
        d = out.result
        got = {k: d[k] for k in ("hausdorff", "hausdorff_rel", "volume_rel_diff")}
        got["reference_unbounded"] = d["unbounded_ref"]
        if d["unbounded"] != d["unbounded_ref"]:
            got["hausdorff_note"] = "unbounded flag differs from the reference"
        return got

    def measure(self, t: Task, save_mesh: str | None, timeout_s: float | None = None) -> dict:
        kwargs = {"job": {"case": t.case_spec}, "evaluator": t.evaluator,
                  "threads": self.s.threads, "warmup": self.s.warmup,
                  "warmup_skip_above_s": _WARMUP_SKIP_ABOVE_S,
                  "save_mesh_path": save_mesh}
        done = self.sweep.call(Call("csgbench.harness.measure:evaluate_job", kwargs,
                                    timeout_s=timeout_s or self.s.timeout_s,
                                    mem_limit_mb=self.s.mem_limit_mb, cpus=self.s.cpus,
                                    out_files=("save_mesh_path",)))
        out = done.isolated()
        if out.status == "ok":
            measured = out.result
            if isinstance(measured.get("wall_s"), (int, float)):
                pair = (t.case_spec, t.evaluator)
                self.spent[pair] = self.spent.get(pair, 0.0) + measured["wall_s"]
            for k in ("params", "n_primitives", "faces_total", "faces_min", "faces_max", "tree"):
                if measured.get(k) is not None:
                    self.case_info.setdefault(t.case_spec, {})[k] = measured[k]
            for w in measured.pop("warnings", None) or []:
                log.warning("%s: %s", t.case_spec, w)
        else:
            base = out.baseline_rss_mb
            measured = {"status": out.status, "error": out.error,
                        "peak_rss_mb": out.max_rss_mb, "baseline_rss_mb": base,
                        # the same meaning as in an ok record: the increase over the baseline
                        "peak_mem_mb": (out.max_rss_mb - base) if out.status == "mle"
                        and base is not None and out.max_rss_mb is not None else None}
            # the case's sizes the worker reported before it was stopped
            for k, v in (out.progress.get("case_info") or {}).items():
                if v is not None:
                    self.case_info.setdefault(t.case_spec, {}).setdefault(k, v)
            if out.extra.get("traceback"):
                measured["traceback"] = out.extra["traceback"]
            defect = out.progress.get("defect")
            if defect:  # the input was defective before the evaluator crashed or hung on it
                measured = {**measured, "status": "invalid_input", "error": defect["message"],
                            "input_check": defect["check"], "evaluator_status": out.status,
                            "evaluator_error": out.error}
        measured.setdefault("evaluator", t.evaluator)
        measured["threads_requested"] = self.s.threads
        measured["cpus"] = measured.get("cpus") or self.s.cpus
        if done.where:
            measured["_where"] = done.where
        return measured

    def mesh_path(self, t: Task) -> str | None:
        keep = self.s.keep_meshes
        if keep == "none" or (keep == "first" and t.repeat != 0):
            return None
        d = self.mesh_dir / case_slug(t.case_spec)
        d.mkdir(parents=True, exist_ok=True)
        return str(d / f"{t.evaluator}-r{t.repeat}.npz")

    # -- the reference of a case
    def offer_reference(self, t: Task, measured: dict, mesh: str | None) -> None:
        """An ok run of an exact evaluator of :data:`REFERENCE_ORDER` in this sweep: its mesh
        can be the case's reference, with no run of its own."""
        if t.evaluator in REFERENCE_ORDER and measured.get("status") == "ok" and mesh \
                and os.path.exists(mesh):
            self.ref_offers.setdefault(t.case_spec, {}).setdefault(t.evaluator, mesh)

    def reference_order(self, case_spec: str) -> tuple[str, ...]:
        """The exact evaluators to try, fastest for the input first: corefinement for a tree
        of closed manifolds without complements, Nef where complements need it."""
        tree = str(self.case_info.get(case_spec, {}).get("tree") or "")
        if "~" in tree:
            return ("cgal-nef",) + tuple(e for e in REFERENCE_ORDER if e != "cgal-nef")
        return ("cgal-corefine",) + tuple(e for e in REFERENCE_ORDER if e != "cgal-corefine")

    def reference(self, case_spec: str) -> dict:
        """The case's reference (computed once): an exact evaluator's own ok run in the
        sweep, else a run of the candidates in :meth:`reference_order` under the
        reference's own time limit."""
        with self.measured:  # the exact evaluators' runs of the case that have started
            self.measured.wait_for(lambda: not self.measuring.get(case_spec))
        lock = self.case_locks.setdefault(case_spec, threading.Lock())
        with lock:
            meta = self.refs.get(case_spec)
            digest = self.inputs_hash.get(case_spec)
            if meta is not None and meta.get("inputs_sha256") == digest:
                return meta
            ref_file = str(self.refs.mesh_path(case_spec))
            self.refs.dir.mkdir(parents=True, exist_ok=True)
            offers = self.ref_offers.get(case_spec, {})
            tried = {}
            limit = self.s.reference_timeout_s or self.s.timeout_s
            # the first candidate that succeeds, whatever ran first: the same reference
            # locally and on Dask, where the runs end in another order
            for cand in self.reference_order(case_spec):
                if cand in offers:
                    shutil.copyfile(offers[cand], ref_file)
                    tried[cand] = "ok"
                    return self.refs.put(case_spec, cand, tried, inputs_sha256=digest)
                say(f"csgbench: computing the reference of {case_spec} with {cand} "
                    f"(limit {limit:g} s; --reference-timeout)" if limit else
                    f"csgbench: computing the reference of {case_spec} with {cand}")
                measured = self.measure(Task(case_spec, cand, 0), ref_file, timeout_s=limit)
                tried[cand] = measured.get("status")
                if measured.get("status") == "ok":
                    return self.refs.put(case_spec, cand, tried, inputs_sha256=digest)
            say(f"csgbench: no reference for {case_spec}: "
                + ", ".join(f"{k} {v}" for k, v in tried.items()))
            return self.refs.put(case_spec, None, tried, inputs_sha256=digest)


@functools.lru_cache(maxsize=4)
def _exact_result(case_spec: str) -> tuple:
    """The known result of a case, built once per sweep (every repeat and evaluator of the
    case is checked against it; building loads the model)."""
    from csgbench.cases.registry import build_case
    return build_case(case_spec).exact_result


@functools.lru_cache(maxsize=4)
def _self_intersection(case_spec: str) -> str | None:
    """Why the known result of a case is not a triangle-for-triangle answer, or None.

    P ∩ P is P's solid; for a self-intersecting P (horse, cow) that solid's surface is P's
    triangles cut along the self-intersections with the buried parts gone, not P's own
    triangles, so such a run is judged by the reference alone."""
    test = exact_self_intersection_test()
    return test("P", *_exact_result(case_spec)) if test is not None else None


def exact_result_check(case_spec: str, mesh: str | None) -> dict:
    """``exact_match`` (and ``exact_match_detail``) of a run whose case knows its exact result
    (P ∩ P is P): the saved output compared with it triangle for triangle; ``{}`` for other
    cases. Done here in the parent: it only reads files and builds a small case."""
    from csgbench.cases.registry import case_has_exact_result
    try:
        if not case_has_exact_result(case_spec):
            return {}
    except ValueError:
        return {}
    if not mesh or not os.path.exists(mesh):
        return {"exact_match": None, "exact_match_detail": "output mesh not kept"}
    from .exact_match import same_triangles
    from .treeio import load_mesh
    try:
        V, F = _exact_result(case_spec)
        W, G, unbounded = load_mesh(mesh)
        defect = _self_intersection(case_spec)
    except Exception as exc:  # noqa: BLE001 - a missing model, an unreadable file
        return {"exact_match": None, "exact_match_detail": f"not checked: {exc}"}
    if defect is not None:
        return {"exact_match": None,
                "exact_match_detail": f"not checked: the known result {defect}, so its solid's "
                                      "surface is not its own triangles"}
    if unbounded:
        return {"exact_match": False, "exact_match_detail": "the output is unbounded"}
    ok, why = same_triangles(W, G, V, F)
    return {"exact_match": ok, "exact_match_detail": why}


_WARMUP_SKIP_ABOVE_S = 5.0

# A run that ends like this is not repeated: the next repeat would end the same way, and a
# time limit hit by every repeat would multiply the sweep's length for nothing.
_SETTLED = {"tle", "mle", "unsupported", "unavailable", "skipped", "invalid_input"}


def sweep_tasks(case_specs: list[str], evaluators: list[str], repeat: int) -> list[Task]:
    """The sweep's runs in order: case by case, and within a case repeat by repeat, each
    evaluator in turn. The exact baselines come first in every round: a case's reference waits
    only for their runs that have started (BenchTasks.reference), so one of them offers its
    mesh before another run needs it. Evaluators alternate so that a machine slowed for a while
    (another tenant, a frequency step) slows the runs of all of them alike: their ratios,
    measured side by side, keep less of it than when one evaluator's repeats all came first."""
    order: dict[str, int] = {}
    for i, name in enumerate(list(REFERENCE_ORDER) + evaluators):
        order.setdefault(name, i)
    ranked = sorted(evaluators, key=order.__getitem__)
    return [Task(c, e, r) for c in case_specs for r in range(repeat) for e in ranked]


def run_sweep(case_specs: list[str], evaluators: list[str], settings: RunSettings,
              progress: bool = True) -> list[dict]:
    """Run every case with every evaluator ``settings.repeat`` times; return the new records."""
    evaluators = select_evaluators(evaluators)
    specs = [canonical_case_spec(c) for c in case_specs]
    tasks_of = BenchTasks(settings, {c: inputs_sha256(c) for c in specs})
    tasks = sweep_tasks(specs, evaluators, settings.repeat)
    options = SweepOptions(out=Path(settings.out), jobs=settings.jobs,
                           executor=settings.executor, scheduler=settings.scheduler,
                           resume=settings.resume, progress=progress)
    return Sweep(tasks_of, options).run(tasks)


def inputs_sha256(case_spec: str) -> str | None:
    """One hash of the contents of every file the case reads (None when it reads none)."""
    from csgbench.cases.registry import case_input_files
    files = case_input_files(case_spec)
    if not files:
        return None
    h = hashlib.sha256()
    for f in files:
        h.update(str(f).encode() + b"\0")
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
        h.update(b"\0")
    return h.hexdigest()[:16]
