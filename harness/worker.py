"""The child side of an isolated run: ``python -m csgbench.harness.worker REQUEST.json RESPONSE.json``.

The request names a function (``"module:function"``) and its keyword arguments; the worker
applies the CPU affinity and memory cap it is given, calls the function and writes what it
returns (a JSON-able dict) to the response file. Everything that can crash, hang or eat memory
(the evaluators, mesh I/O, distance computations) runs here, never in the harness itself.
"""
from __future__ import annotations

import importlib
import json
import os
import resource
import sys
import traceback

__all__ = ["main", "report_progress", "PROGRESS_ENV"]

#: The environment variable naming the file where :func:`report_progress` writes.
PROGRESS_ENV = "CSGBENCH_PROGRESS_FILE"
_progress: dict = {}


def report_progress(**fields) -> None:
    """Tell the parent something before the call returns (merged with what was told before).
    ``baseline_rss_mb`` starts the memory cap, which then limits the increase over it; the
    fields come back in :attr:`IsolatedOutcome.progress` even when the worker is killed (a
    ``tle`` or ``mle`` record still knows the case's sizes). A no-op outside a worker."""
    path = os.environ.get(PROGRESS_ENV)
    if not path:
        return
    from .records import _jsonable
    _progress.update(fields)
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(_jsonable(_progress), fh)
    os.replace(tmp, path)


def _apply_limits(req: dict) -> None:
    cpus = req.get("cpus")
    if cpus:
        try:
            os.sched_setaffinity(0, set(cpus))
        except (AttributeError, OSError):
            pass
    cap = req.get("mem_limit_mb")
    if cap:
        # The parent enforces the cap on resident memory; this address-space limit is only a
        # backstop against a runaway allocation between two of its checks. Address space is
        # far larger than resident memory (thread stacks, allocator arenas), hence the margin.
        limit = int((2 * cap + 4096) * 2**20)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    req_path, resp_path = argv
    with open(req_path) as fh:
        req = json.load(fh)
    _apply_limits(req)
    mod, _, fn = req["call"].partition(":")
    try:
        out = getattr(importlib.import_module(mod), fn)(**req.get("kwargs", {}))
        resp = {"ok": True, "result": out}
    except MemoryError:
        resp = {"ok": False, "kind": "mle", "error": "MemoryError (memory cap reached)"}
    except BaseException as exc:  # noqa: BLE001 - the worker reports every failure
        msg = f"{type(exc).__name__}: {exc}"
        kind = "mle" if "bad_alloc" in msg or "std::bad_alloc" in msg else "fail"
        resp = {"ok": False, "kind": kind, "error": msg,
                "traceback": traceback.format_exc(limit=20)}
    from .records import _jsonable
    tmp = resp_path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(_jsonable(resp), fh)
    os.replace(tmp, resp_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
