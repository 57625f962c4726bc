"""Result records: append-only JSON Lines, one record per run, flushed as each run ends.

``pandas.read_json(path, lines=True)`` (or :func:`load_records`) loads them in one call.
A killed sweep loses nothing already measured; ``--resume`` skips the runs whose key
(:func:`run_key`) is already in the file. The key holds a content hash of every input file
(``inputs_sha256``), so a run on a changed file is run again.

One process writes a results file at a time (:func:`exclusive_records`: a lock on
``FILE.lock``; a second process says so and stops). A last line torn by a crash mid-write is
moved to ``FILE.torn`` before anything is appended, so the next record starts on a line of
its own and the file stays loadable.

Memory: ``peak_mem_mb`` and the cap (``mem_limit_mb``) mean the same thing, the evaluation's
increase of the worker's resident memory over its baseline (the resident size of the worker
once Python, the harness and the case are loaded, before the evaluation starts);
``peak_rss_mb`` is the worker's total resident high-water mark.

Distances (:data:`METRICS`): every sweep compares a result with a reference by
:func:`csgbench.harness.metrics.compare`, one definition of each relative figure for all of them (the
benchmark: output and the case's reference; identities: lhs and rhs; random trees: output and
the oracle's).

``schema`` (:data:`SCHEMA`) says which definitions a record follows: records without it were
written before the metrics were unified (schema 1), when the benchmark's ``hausdorff_rel`` was
relative to the reference's bounding box alone and its ``volume_rel_diff`` to the reference's
volume, and the random trees' ``hausdorff_rel`` to the oracle's bounding box.
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import math
import os
from pathlib import Path
from typing import Any, Iterator

import numpy as np

__all__ = ["SCHEMA", "METRICS", "RUN_FIELDS", "IDENTITY_FIELDS", "RANDOM_TREE_FIELDS", "STATUSES", "append_record",
           "read_records", "load_records", "run_key", "done_keys", "end_to_end_s",
           "exclusive_records", "quarantine_torn_line", "RecordsBusy", "is_crash",
           "CRASH_REASONS", "complete_record"]

log = logging.getLogger("csgbench")

#: The version of the records' fields and their definitions (``schema`` of every record).
SCHEMA = 2

#: The distances of a result to a reference, as :func:`csgbench.harness.metrics.compare` defines them.
METRICS = {
    "hausdorff": "symmetric Hausdorff distance of the two surfaces (sampled, double precision; "
                 "0 when they are the same triangles exactly; inf when one is empty)",
    "bbox_diagonal": "diagonal of the bounding box of both meshes' used vertices together",
    "hausdorff_rel": "hausdorff / bbox_diagonal (0 for two empty meshes)",
    "volume_rel_diff": "(|volume - reference volume| less what the rounding of both meshes' "
                       "vertices to doubles can explain) / max(|volume|, |reference volume|) of "
                       "the signed volumes (0 when both are 0)",
}

# status of a run
STATUSES = ("ok", "fail", "tle", "mle", "unsupported", "invalid_input", "unavailable", "skipped")

# Every run record has these keys (None where a value does not apply or was not measured).
RUN_FIELDS = {
    "kind": "'run' for a benchmark run",
    "schema": "SCHEMA of the record",
    "run_id": "unique id of this record",
    "case": "case name, e.g. ring_spheres",
    "case_spec": "the full case spec, e.g. ring_spheres:n=20,op=difference",
    "params": "the case's resolved parameters (dict)",
    "tree": "the CSG tree in the text form",
    "evaluator": "registry name of the evaluator",
    "evaluator_version": "library version",
    "repeat": "repeat index, 0-based",
    "status": "one of STATUSES",
    "error": "message for any status other than ok (the reason), else None",
    "input_check": "for invalid_input: the check that fired (a name of "
                   "csgbench.harness.input_checks.CHECKS, or 'evaluator' for the library's own refusal)",
    "input_checks_skipped": "input checks that could not run (e.g. self_intersection "
                            "without ncsg's module), else None",
    "evaluator_status": "for invalid_input: what the evaluator itself did with the input",
    "evaluator_error": "for invalid_input: the evaluator's own message, if any",
    "wall_s": "wall time of the evaluation alone (seconds)",
    "convert_s": "time converting into and out of the library's structures (seconds)",
    "warmup_s": "wall times of the untimed warm-up evaluations (list)",
    "peak_mem_mb": "the evaluation's increase of resident memory: the worker's high-water "
                   "mark minus its baseline before the evaluation (what --mem-limit caps)",
    "peak_rss_mb": "the worker's total resident high-water mark (baseline included)",
    "baseline_rss_mb": "the worker's resident size before the evaluation",
    "inputs_sha256": "content hash of every input file of the case (part of the resume key)",
    "retry_of": "run_id of the crashed run this record retries (--retry-failed), else None",
    "n_primitives": "number of primitives (leaves) in the tree",
    "primitives": "number of distinct primitives the evaluator was given (csgbench.harness.program: "
                  "leaves holding the same mesh object are one primitive; the same for every "
                  "evaluator of a case)",
    "faces_total": "input faces, all primitives", "faces_min": "smallest primitive",
    "faces_max": "largest primitive",
    "tris_in": "input triangles (= faces_total)",
    "tris_out": "output triangles", "verts_out": "output vertices",
    "closed": "output has no boundary edge", "oriented": "output consistently oriented",
    "manifold": "output edge-manifold",
    "unbounded": "output denotes an unbounded set",
    "volume": "signed volume of the output mesh",
    "reference": "evaluator whose result is the reference for this case",
    "hausdorff": "METRICS['hausdorff'] of the output to the reference",
    "hausdorff_rel": METRICS["hausdorff_rel"],
    "volume_rel_diff": METRICS["volume_rel_diff"],
    "hausdorff_note": "why a run was not compared, or that its unbounded flag differs",
    "phases": "phase timings reported by the evaluator (dict, seconds)",
    "counters": "counters reported by the evaluator (dict)",
    "threads": "threads the evaluator used",
    "cpus": "CPUs the worker process could run on (list)",
    "timeout_s": "per-run time limit", "mem_limit_mb": "per-run memory cap",
    "mesh_path": "output mesh file (relative to the results file), if kept",
    "exact_match": "output is exactly the case's known result, triangle for triangle with "
                   "bit-identical vertices (cases that have one, e.g. P ∩ P = P); else null",
    "exact_match_detail": "why exact_match is what it is",
    "machine": "dict: host, cpu, n_cpus, mem_gb, os, python",
    "host": "host name that ran it",
    "worker": "Dask worker address that ran it (dask executor only)",
    "libs": "dict of library versions",
    "git_commit": "commit of csgbench that ran it",
    "timestamp": "ISO 8601 UTC, when the run ended",
}


_SIDE = {"status": "what the evaluator did with this side", "error": "its message",
         "s": "its evaluation seconds", "tris": "output triangles",
         "unbounded": "output unbounded", "closed": "output closed",
         "oriented": "output oriented", "volume": "output signed volume",
         "input_defect": "the input check that fired on this side's operands, if any"}

# Every identity verdict record (kind 'identity') has these keys (None where not measured).
IDENTITY_FIELDS = {
    "kind": "'identity'", "schema": "SCHEMA", "id": "unique id of this record", "law": "law id",
    "identity": "the law as text", "family": "operand family", "topology": "Table 5 class",
    "seed": "operand seed", "evaluator": "registry name", "evaluator_version": "version",
    "tol": "relative tolerance of the verdict", "law_unbounded": "a side is unbounded",
    "verdict": "pass, fail, unsupported, error or skipped", "reason": "why",
    "checks_failed": "checks of the verdict that failed (list)",
    "unsupported_kind": "'operands' (refused) or 'tree' (inexpressible) for unsupported",
    "hausdorff": "METRICS['hausdorff'] between the sides",
    "hausdorff_rel": METRICS["hausdorff_rel"], "bbox_diagonal": METRICS["bbox_diagonal"],
    "volume_rel_diff": METRICS["volume_rel_diff"] + " (lhs as the volume, rhs the reference)",
    "operands": "the operands' descriptions (list)", "lhs_tree": "left side",
    "rhs_tree": "right side",
    **{f"{w}_{k}": f"{w}: {d}" for w in ("lhs", "rhs") for k, d in _SIDE.items()},
    "failure_dir": "failure folder of a fail or error", "repro_command": "command reproducing it",
    "harness_error": "traceback of a harness error", "task_s": "seconds the task took",
    "machine": "dict", "host": "host name", "worker": "Dask worker", "libs": "versions",
    "git_commit": "commit", "timestamp": "ISO 8601 UTC",
}

# Every random-tree record (kind 'random_tree') has these keys (None where not measured).
RANDOM_TREE_FIELDS = {
    "kind": "'random_tree'", "schema": "SCHEMA", "seed": "tree seed", "evaluator": "evaluator judged",
    "oracle": "exact evaluator it is compared with", "tree": "the tree text",
    "n_primitives": "leaves", "verdict": "agree, disagree, error or oracle_failed",
    "reason": "why", "tris": "output triangles", "tris_ref": "oracle's",
    "volume": "output volume", "volume_ref": "oracle's", "volume_rel_diff": METRICS["volume_rel_diff"],
    "hausdorff_rel": METRICS["hausdorff_rel"], "tol": "tolerance",
    "machine": "dict", "host": "host name", "worker": "Dask worker", "libs": "versions",
    "git_commit": "commit", "timestamp": "ISO 8601 UTC",
}


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    return v


def append_record(path: str | os.PathLike, record: dict) -> None:
    """Append one record as a line and flush it to disk before returning."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    line = json.dumps(_jsonable(record), ensure_ascii=False, allow_nan=False)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(line + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def read_records(*paths: str | os.PathLike) -> Iterator[dict]:
    """Yield the records of the files; a truncated last line (a killed writer) is skipped."""
    for p in paths:
        p = Path(p)
        if not p.exists():
            continue
        with open(p, encoding="utf-8") as fh:
            for line in fh:
                line = line.strip()
                if not line:
                    continue
                try:
                    yield json.loads(line)
                except json.JSONDecodeError:
                    continue


def load_records(*paths: str | os.PathLike):
    """All records of the files as one pandas DataFrame."""
    import pandas as pd
    return pd.DataFrame.from_records(list(read_records(*paths)))


def run_key(record: dict) -> tuple:
    """What identifies a run for ``--resume``."""
    return (record.get("kind", "run"), record.get("case_spec"), record.get("evaluator"),
            record.get("repeat"), record.get("threads_requested"), record.get("inputs_sha256"))


def done_keys(path: str | os.PathLike, key=run_key) -> set:
    return {key(r) for r in read_records(path)}



def end_to_end_s(record: dict) -> float | None:
    """``convert_s + wall_s`` of a run: the evaluation with the conversion into and out of the
    library's structures (building CGAL's Nef polyhedra, say), which ``wall_s`` alone leaves
    out. None when either is missing, so an unrecorded conversion is never taken as zero."""
    wall, convert = record.get("wall_s"), record.get("convert_s")
    if not isinstance(wall, (int, float)) or not isinstance(convert, (int, float)):
        return None
    total = float(wall) + float(convert)
    return total if math.isfinite(total) else None


def complete_record(record: dict, fields=RUN_FIELDS) -> dict:
    """``record`` with every field of its schema present (None where nothing was measured)."""
    for k in fields:
        record.setdefault(k, None)
    return record


#: How the harness words a lost worker (csgbench.harness.isolation, csgbench.harness.executors): such a
#: ``fail`` says nothing of the evaluator's answer, so ``--retry-failed`` runs it again.
CRASH_REASONS = ("worker crashed with", "worker exited with code", "worker died")


def is_crash(record: dict) -> bool:
    """A ``fail`` whose reason is a crash or a lost worker."""
    return record.get("status") == "fail" and str(record.get("error") or "").startswith(CRASH_REASONS)


class RecordsBusy(RuntimeError):
    """Another process holds the results file's writer lock."""


def quarantine_torn_line(path: str | os.PathLike) -> str | None:
    """Move a torn last line (no newline at the end of the file, not a whole record) to
    ``FILE.torn`` and cut it from the file; a whole record missing only its newline gets one.
    Returns the quarantine file's path when something was moved."""
    path = Path(path)
    if not path.exists():
        return None
    with open(path, "rb+") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size == 0:
            return None
        fh.seek(size - 1)
        if fh.read(1) == b"\n":
            return None
        start, step = size, 1 << 16
        while start > 0:   # the start of the last line
            lo = max(0, start - step)
            fh.seek(lo)
            chunk = fh.read(start - lo)
            nl = chunk.rfind(b"\n")
            if nl >= 0:
                start = lo + nl + 1
                break
            start = lo
        fh.seek(start)
        tail = fh.read()
        try:
            json.loads(tail.decode("utf-8"))
            fh.seek(0, os.SEEK_END)
            fh.write(b"\n")
            return None
        except (UnicodeDecodeError, json.JSONDecodeError):
            pass
        torn = Path(f"{path}.torn")
        with open(torn, "ab") as out:
            out.write(tail + b"\n")
            out.flush()
            os.fsync(out.fileno())
        fh.truncate(start)
        fh.flush()
        os.fsync(fh.fileno())
    log.warning("%s: its last line was torn (%d bytes, a writer killed mid-write); moved to %s",
                path, len(tail), torn)
    return str(torn)


@contextlib.contextmanager
def exclusive_records(path: str | os.PathLike) -> Iterator[Path]:
    """Be the one writer of results file ``path`` for the block.

    Takes a lock on ``FILE.lock`` (released by the kernel when the process dies, so a killed
    sweep leaves no stale lock), raises :class:`RecordsBusy` naming the other process when it
    is held, and quarantines a torn last line before anything is read or appended.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lock_path = Path(f"{path}.lock")
    fh = open(lock_path, "a+", encoding="utf-8")
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            other = fh.read().strip() or "?"
            raise RecordsBusy(f"{path} is being written by another csgbench process (pid "
                              f"{other}); stopping: wait for it or give another --out") from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        quarantine_torn_line(path)
        yield path
    finally:
        fh.close()  # releases the lock
