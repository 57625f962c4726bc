"""Batches of identity verdicts judged in one worker process.

Starting a worker costs more than evaluating and comparing the small operands of a sweep
(Python and the libraries load in ~0.5 s; a side of two 200-face spheres takes milliseconds),
so the verdicts of one ``(family, seed, evaluator)`` — every law over one operand set, whose
sides overlap — are judged in one worker: each distinct side evaluated once, compared in the
same process. The batch worker is still isolated from the sweep: a batch that crashes, hangs
past the time limit or exceeds the memory cap is judged again verdict by verdict, each side in
its own worker (:func:`.sweep.run_identity_task`), so the crash or hang is pinned on its side
and recorded as ``error``; the sides the batch had finished are reused from the cache.
"""
from __future__ import annotations

import itertools
import logging

from harness.isolation import run_isolated

__all__ = ["judge_batch", "run_batch", "group_tasks"]

log = logging.getLogger("csgbench")


def group_tasks(tasks: list[dict]) -> list[list[dict]]:
    """Consecutive tasks of one ``(family, seed, evaluator)`` as one batch (order kept)."""
    key = lambda t: (t["family"], int(t["seed"]), t["evaluator"])  # noqa: E731
    return [list(g) for _, g in itertools.groupby(tasks, key=key)]


def judge_batch(tasks: list[dict], config: dict) -> dict:
    """Worker side: judge ``tasks`` here, one after the other; ``{"records": [...]}``."""
    from .sweep import run_identity_task
    cfg = dict(config, in_process=True)
    return {"records": [run_identity_task(t, cfg) for t in tasks]}


def run_batch(tasks: list[dict], config: dict) -> list[dict]:
    """Parent side: the records of ``tasks``, from one batch worker or, if it dies, one by one.

    The batch gets one worker's limits (``timeout_s``, ``mem_limit_mb`` of ``config``).
    """
    from .sweep import run_identity_task
    if len(tasks) > 1:
        out = run_isolated("harness.identities.batch:judge_batch",
                           {"tasks": tasks, "config": config},
                           timeout_s=config.get("timeout_s"),
                           mem_limit_mb=config.get("mem_limit_mb"))
        if out.status == "ok":
            recs = out.result["records"]
            for r in recs:
                r["batch"] = len(tasks)
            return recs
        t = tasks[0]
        log.warning("identity batch %s s%s %s: %s (%s); judging its %d verdicts one by one",
                    t["family"], t["seed"], t["evaluator"], out.status, out.error, len(tasks))
    return [run_identity_task(t, config) for t in tasks]
