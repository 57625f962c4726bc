"""One measured evaluation, run inside a worker process (see :mod:`csgbench.harness.isolation`).

:func:`evaluate_job` builds the case (or loads a saved tree), checks the input, runs warm-ups,
then one timed evaluation, checks the output and measures it against a reference mesh. It
returns the measured part of a run record; the harness adds the environment columns.
"""
from __future__ import annotations

import os
import time
import traceback
from typing import Any

import numpy as np

from .evaluator import (Capabilities, EvaluationError, InputRejected, Result, Unavailable,
                        Unsupported)
from .input_checks import Defect, InputFileError, check_tree
from .mesh import inspect_mesh
from .memory import peak_rss_mb, reset_peak_rss, rss_mb
from .program import count_primitives
from .registry import get_evaluator
from .tree import Complement, format_tree, iter_nodes, primitives
from .treeio import load_mesh, load_tree, save_mesh
from .worker import report_progress

__all__ = ["evaluate_job", "load_job_tree", "output_checks", "exact_self_intersection_test"]

# The case's sizes, in every record of the run whatever its outcome.
_CASE_SIZES = ("params", "n_primitives", "primitives", "faces_total", "faces_min", "faces_max",
               "tree", "tris_in")


def load_job_tree(job: dict):
    """The tree of a job: ``{"case": spec}`` or ``{"tree_file": path}``.

    Returns ``(tree, case_info)`` where case_info holds the case's stats and warnings.
    """
    if "case" in job:
        from csgbench.cases import build_case
        inst = build_case(job["case"])
        info = dict(inst.stats)
        info.update(case=inst.name, case_spec=inst.spec, params={**inst.facts, **inst.params},
                    warnings=inst.warnings)
        return inst.tree, info
    tree = load_tree(job["tree_file"])
    faces = [p.n_faces for p in primitives(tree)]
    info = {"n_primitives": len(faces), "faces_total": sum(faces),
            "faces_min": min(faces), "faces_max": max(faces)}
    return tree, info


def exact_self_intersection_test():
    """ncsg's exact self-intersection test for the input checks, or None when ncsg is not
    built (the check is then recorded as skipped)."""
    try:
        from csgbench.evaluator.adapter import _module, self_intersection_defect
        _module()
    except (ImportError, Unavailable):
        return None
    return self_intersection_defect


def _validate(tree, caps: Capabilities) -> tuple[Defect | None, list[str]]:
    """The input checks of :mod:`csgbench.harness.input_checks` for an evaluator with ``caps``."""
    return check_tree(tree, caps, exact_test=exact_self_intersection_test())


def output_checks(res: Result) -> dict:
    rep = inspect_mesh(res.V, res.F)
    return {"tris_out": rep.n_faces, "verts_out": rep.n_vertices, "closed": rep.closed,
            "oriented": rep.oriented, "manifold": rep.manifold, "unbounded": bool(res.unbounded),
            "volume": rep.volume}


def _one_run(ev, tree, threads) -> tuple[Result, float, float, float]:
    t0 = time.perf_counter()
    prepared = ev.prepare(tree, threads)
    t1 = time.perf_counter()
    computed = ev.compute(prepared)
    t2 = time.perf_counter()
    res = ev.finish(computed)
    t3 = time.perf_counter()
    # A library that converts inside its one call reports how long that took
    # (Result.convert_s): it moves from the evaluation time to the conversion time.
    wall = (t2 - t1) - res.convert_s
    convert = (t1 - t0) + (t3 - t2) + res.convert_s
    return res, wall, convert, t3 - t0


def evaluate_job(job: dict, evaluator: str, threads: int | None = None, warmup: int = 1,
                 warmup_skip_above_s: float = 5.0, save_mesh_path: str | None = None) -> dict:
    """Build, validate, warm up, time, check. Returns the measured fields of a run record."""
    rec: dict[str, Any] = {"evaluator": evaluator, "threads_requested": threads}
    try:
        ev = get_evaluator(evaluator)
        ev.check_available()
        rec["evaluator_version"] = ev.version()
    except Unavailable as exc:
        rec.update(status="unavailable", error=str(exc))
        return rec
    try:
        tree, info = load_job_tree(job)
    except InputFileError as exc:  # a file the readers (or openscad) refuse: no mesh to evaluate
        rec.update(status="invalid_input", error=str(exc), input_check="read",
                   evaluator_status=None, evaluator_error="not run: no mesh was read")
        return rec
    except Exception as exc:
        from csgbench.cases import Skip
        if isinstance(exc, Skip):
            rec.update(status="skipped", error=str(exc))
            return rec
        raise
    rec.update(info)
    rec["tree"] = format_tree(tree)
    rec["primitives"] = count_primitives(tree)  # what every evaluator is given (one rule)
    rec["tris_in"] = info["faces_total"]
    # the parent keeps these even if the evaluation is then killed (tle, mle)
    report_progress(case_info={k: rec.get(k) for k in _CASE_SIZES})
    caps = ev.capabilities

    defect, skipped = _validate(tree, caps)
    rec["input_checks_skipped"] = skipped or None
    if not caps.complement and any(isinstance(n, Complement) for n in iter_nodes(tree)):
        from .complements import eliminate_complements
        try:
            tree = eliminate_complements(tree)
        except Unsupported as exc:
            if defect is None:
                rec.update(status="unsupported", error=f"{evaluator}: {exc}")
                return rec

    # A defective input is recorded as invalid_input, but the evaluator still runs on it:
    # what each library does with bad input is what the identity sweeps study.
    # Memory is measured on the first evaluation in this fresh process: after it, the
    # allocator keeps freed pages resident and a second call would seem to need nothing.
    # The first evaluation is an untimed warm-up unless it takes longer than
    # ``warmup_skip_above_s``: load-time effects do not matter at that scale, so it is the
    # timed sample and the run costs one evaluation, not two.
    warm: list[float] = []
    if defect is not None:
        # the parent records the defect even if the library then kills this process
        report_progress(defect={"message": defect.message, "check": defect.check})
    try:
        rss0 = rss_mb()
        reset_peak_rss()  # where it cannot, the peak counts from start-up: an upper bound
        report_progress(baseline_rss_mb=rss0)  # the memory cap counts from here
        res, wall, convert, total = _one_run(ev, tree, threads)
        peak_total = peak_rss_mb()
        peak = peak_total - rss0
        n_warm = warmup if defect is None else 0
        while n_warm > 0 and total <= warmup_skip_above_s:
            warm.append(total)
            n_warm -= 1
            res, wall, convert, total = _one_run(ev, tree, threads)
    except (Unsupported, Unavailable) as exc:
        status = "unsupported" if isinstance(exc, Unsupported) else "unavailable"
        return _finish_defect(rec, defect, status, str(exc))
    except MemoryError:
        return _finish_defect(rec, defect, "mle", "MemoryError")
    except InputRejected as exc:  # the library's own checks refused the input
        if defect is None:
            defect = Defect("evaluator", str(exc))
        return _finish_defect(rec, defect, "invalid_input", str(exc))
    except Exception as exc:  # EvaluationError, a library's own exception, ValueError on bad input
        msg = f"{type(exc).__name__}: {exc}"
        status = "mle" if "bad_alloc" in msg else "fail"
        if not isinstance(exc, (EvaluationError, ValueError)):
            rec["traceback"] = traceback.format_exc(limit=8)
        return _finish_defect(rec, defect, status, msg)

    rec.update(wall_s=wall, convert_s=convert, warmup_s=warm, peak_mem_mb=max(peak, 0.0),
               peak_rss_mb=peak_total, baseline_rss_mb=rss0,
               phases=res.phases, counters=res.counters, threads=res.threads,
               cpus=sorted(os.sched_getaffinity(0)), notes=res.notes or None)
    rec.update(output_checks(res))
    if save_mesh_path:
        save_mesh(save_mesh_path, res.V, res.F, res.unbounded)
        rec["mesh_file"] = save_mesh_path
    if defect is not None:
        return _finish_defect(rec, defect, "ok", None)
    rec["status"] = "ok"
    rec["error"] = None
    return rec


def _finish_defect(rec: dict, defect: Defect | None, status: str, error: str | None) -> dict:
    if defect is None:
        rec.update(status=status, error=error)
    else:
        rec.update(status="invalid_input", error=defect.message, input_check=defect.check,
                   evaluator_status=status, evaluator_error=error)
    return rec

