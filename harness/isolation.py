"""The parent side of an isolated run: one fresh worker process per call, with a time limit,
a memory cap on its resident set, and crash containment.

:func:`run_isolated` never raises for anything the worker does: a timeout gives status
``tle``, the memory cap ``mle``, a crash (signal, non-zero exit, no response) ``fail`` with the
reason, so a sweep always goes on.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

__all__ = ["IsolatedOutcome", "run_isolated"]

_POLL_S = 0.02


@dataclass
class IsolatedOutcome:
    status: str                    # "ok" (the function returned), "fail", "tle", "mle"
    result: dict | None = None     # what the function returned, when ok
    error: str | None = None
    elapsed_s: float = 0.0
    max_rss_mb: float | None = None  # largest resident size the parent saw
    stderr_tail: str = ""
    extra: dict = field(default_factory=dict)


def _tree_rss_mb(proc: psutil.Process) -> float:
    total = 0
    try:
        procs = [proc] + proc.children(recursive=True)
    except psutil.Error:
        return 0.0
    for p in procs:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total / 2**20


def _die_with_parent() -> None:
    """In the child before exec: get SIGKILL when the launching thread's process dies, so a
    killed sweep (or a killed Dask worker) leaves no evaluation running unsupervised."""
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    except OSError:
        pass


def _kill_tree(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass


def run_isolated(call: str, kwargs: dict, *, timeout_s: float | None = None,
                 mem_limit_mb: float | None = None, cpus: list[int] | None = None,
                 env: dict | None = None) -> IsolatedOutcome:
    """Run ``call`` (``"module:function"``) with ``kwargs`` in a fresh Python process."""
    with tempfile.TemporaryDirectory(prefix="csgbench-worker-") as tmp:
        req_path, resp_path = Path(tmp) / "request.json", Path(tmp) / "response.json"
        err_path = Path(tmp) / "stderr.txt"
        req_path.write_text(json.dumps({"call": call, "kwargs": kwargs, "cpus": cpus,
                                        "mem_limit_mb": mem_limit_mb}))
        penv = dict(os.environ if env is None else env)
        penv.setdefault("PYTHONUNBUFFERED", "1")
        t0 = time.perf_counter()
        with open(err_path, "wb") as err:
            proc = subprocess.Popen(
                [sys.executable, "-m", "harness.worker", str(req_path), str(resp_path)],
                stdin=subprocess.DEVNULL, stdout=err, stderr=err, env=penv,
                start_new_session=True,  # its own process group: kill takes its children too
                preexec_fn=_die_with_parent)
            ps = psutil.Process(proc.pid)
            status, reason, peak = None, None, 0.0
            while True:
                rc = proc.poll()
                if rc is not None:
                    break
                elapsed = time.perf_counter() - t0
                if timeout_s is not None and elapsed > timeout_s:
                    _kill_tree(proc)
                    status, reason = "tle", f"time limit {timeout_s:g} s exceeded"
                    break
                rss = _tree_rss_mb(ps)
                peak = max(peak, rss)
                if mem_limit_mb is not None and rss > mem_limit_mb:
                    _kill_tree(proc)
                    status, reason = "mle", f"memory cap {mem_limit_mb:g} MB exceeded (resident {rss:.0f} MB)"
                    break
                time.sleep(_POLL_S)
        elapsed = time.perf_counter() - t0
        tail = err_path.read_text(errors="replace")[-4000:] if err_path.exists() else ""
        if status is not None:
            return IsolatedOutcome(status, error=reason, elapsed_s=elapsed, max_rss_mb=peak,
                                   stderr_tail=tail)
        if resp_path.exists():
            resp = json.loads(resp_path.read_text())
            if resp.get("ok"):
                return IsolatedOutcome("ok", result=resp["result"], elapsed_s=elapsed,
                                       max_rss_mb=peak, stderr_tail=tail)
            return IsolatedOutcome(resp.get("kind", "fail"), error=resp.get("error"),
                                   elapsed_s=elapsed, max_rss_mb=peak, stderr_tail=tail,
                                   extra={"traceback": resp.get("traceback")})
        rc = proc.returncode
        if rc is not None and rc < 0:
            try:
                name = signal.Signals(-rc).name
            except ValueError:
                name = f"signal {-rc}"
            why = f"worker crashed with {name}"
        else:
            why = f"worker exited with code {rc} and no response"
        last = [ln for ln in tail.strip().splitlines() if ln.strip()][-1:]
        if last:
            why += f": {last[0][:300]}"
        kind = "mle" if "bad_alloc" in tail or "MemoryError" in tail else "fail"
        return IsolatedOutcome(kind, error=why, elapsed_s=elapsed, max_rss_mb=peak, stderr_tail=tail)
