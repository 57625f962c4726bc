"""Result records: append-only JSON Lines, one record per run, flushed as each run ends.

``pandas.read_json(path, lines=True)`` (or :func:`load_records`) loads them in one call.
A killed sweep loses nothing already measured; ``--resume`` skips the runs whose key
(:func:`run_key`) is already in the file.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Iterator

import numpy as np

__all__ = ["RUN_FIELDS", "STATUSES", "append_record", "read_records", "load_records",
           "run_key", "done_keys", "end_to_end_s"]

# status of a run
STATUSES = ("ok", "fail", "tle", "mle", "unsupported", "invalid_input", "unavailable", "skipped")

# Every run record has these keys (None where a value does not apply or was not measured).
RUN_FIELDS = {
    "kind": "'run' for a benchmark run",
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
    "evaluator_status": "for invalid_input: what the evaluator itself did with the input",
    "evaluator_error": "for invalid_input: the evaluator's own message, if any",
    "wall_s": "wall time of the evaluation alone (seconds)",
    "convert_s": "time converting into and out of the library's structures (seconds)",
    "warmup_s": "wall times of the untimed warm-up evaluations (list)",
    "peak_mem_mb": "resident high-water mark during the evaluation minus resident size before it",
    "n_primitives": "number of primitives (leaves) in the tree",
    "faces_total": "input faces, all primitives", "faces_min": "smallest primitive",
    "faces_max": "largest primitive",
    "tris_in": "input triangles (= faces_total)",
    "tris_out": "output triangles", "verts_out": "output vertices",
    "closed": "output has no boundary edge", "oriented": "output consistently oriented",
    "manifold": "output edge-manifold",
    "unbounded": "output denotes an unbounded set",
    "volume": "signed volume of the output mesh",
    "reference": "evaluator whose result is the reference for this case",
    "hausdorff": "symmetric Hausdorff distance to the reference",
    "hausdorff_rel": "hausdorff / bounding-box diagonal of the reference",
    "volume_rel_diff": "|volume - reference volume| / |reference volume|",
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
            record.get("repeat"), record.get("threads_requested"))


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
