"""The parent side of an isolated run: one fresh worker process per call, with a time limit,
a memory cap on its resident set, and crash containment.

:func:`run_isolated` never raises for anything the worker does: a timeout gives status
``tle``, the memory cap ``mle``, a crash (signal, non-zero exit, no response) ``fail`` with the
reason, so a sweep always goes on.

The memory cap is on the evaluation's increase of resident memory over the worker's baseline:
the worker reports its baseline (:func:`csgbench.harness.worker.report_progress`) once Python, the
harness and the case are loaded; before that only the worker's address-space backstop
applies. (So ``--mem-limit 50`` caps what the evaluation itself adds, not the interpreter.)

Each worker runs in a temporary folder of its own (also its ``TMPDIR``), removed by the
parent when the call ends, however the worker ended. A folder left by a parent that was
itself killed is removed by the next call of any process (its owner file names a dead pid).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

__all__ = ["IsolatedOutcome", "run_isolated", "remove_stale_worker_folders"]

# How often the parent samples the worker's memory and checks its time limit. It waits on the
# process meanwhile (proc.wait), so a worker that ends is seen at once whatever the interval;
# a short interval only burns the parent's CPU (at 20 ms, sampling the process tree took
# about as much CPU as the measured evaluations on a 2-core machine).
_POLL_S = 0.1


@dataclass
class IsolatedOutcome:
    status: str                    # "ok" (the function returned), "fail", "tle", "mle"
    result: dict | None = None     # what the function returned, when ok
    error: str | None = None
    elapsed_s: float = 0.0
    max_rss_mb: float | None = None  # largest resident size the parent saw
    stderr_tail: str = ""
    extra: dict = field(default_factory=dict)
    baseline_rss_mb: float | None = None  # the worker's resident size before the evaluation
    progress: dict = field(default_factory=dict)  # what the worker reported before it ended


_PREFIX = "csgbench-worker-"
_OWNER = "owner.json"
_swept = False


def _owner_alive(folder: Path) -> bool:
    """Whether the process that made ``folder`` still runs (same pid and start time)."""
    try:
        own = json.loads((folder / _OWNER).read_text())
        pid, started = int(own["pid"]), float(own["started"])
    except (OSError, ValueError, KeyError, TypeError):
        return True  # being written right now, or not ours to judge
    try:
        return abs(psutil.Process(pid).create_time() - started) < 1.0
    except psutil.NoSuchProcess:
        return False
    except psutil.Error:
        return True


def remove_stale_worker_folders(root: str | None = None) -> list[str]:
    """Remove the worker folders whose parent process is gone (killed with SIGKILL, say)."""
    removed = []
    base = Path(root or tempfile.gettempdir())
    try:
        folders = [p for p in base.iterdir() if p.name.startswith(_PREFIX) and p.is_dir()]
    except OSError:
        return removed
    for folder in folders:
        if (folder / _OWNER).exists() and not _owner_alive(folder):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(str(folder))
    return removed


def _read_progress(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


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
    global _swept
    if not _swept:  # once per process: folders of killed sweeps
        _swept = True
        remove_stale_worker_folders()
    tmp = tempfile.mkdtemp(prefix=_PREFIX)
    try:
        me = psutil.Process()
        (Path(tmp) / _OWNER).write_text(json.dumps({"pid": me.pid, "started": me.create_time()}))
        return _run_in(Path(tmp), call, kwargs, timeout_s, mem_limit_mb, cpus, env)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run_in(tmp: Path, call: str, kwargs: dict, timeout_s: float | None,
            mem_limit_mb: float | None, cpus: list[int] | None,
            env: dict | None) -> IsolatedOutcome:
    from .worker import PROGRESS_ENV
    req_path, resp_path = tmp / "request.json", tmp / "response.json"
    err_path = tmp / "stderr.txt"
    progress_path = tmp / "progress.json"
    work = tmp / "tmp"
    work.mkdir()
    req_path.write_text(json.dumps({"call": call, "kwargs": kwargs, "cpus": cpus,
                                    "mem_limit_mb": mem_limit_mb}))
    penv = dict(os.environ if env is None else env)
    penv.setdefault("PYTHONUNBUFFERED", "1")
    penv[PROGRESS_ENV] = str(progress_path)
    penv["TMPDIR"] = str(work)  # what libraries write to tempfile goes with the folder
    t0 = time.perf_counter()
    baseline = None
    with open(err_path, "wb") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "csgbench.harness.worker", str(req_path), str(resp_path)],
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
            if baseline is None and progress_path.exists():
                baseline = _read_progress(progress_path).get("baseline_rss_mb")
            if mem_limit_mb is not None and baseline is not None and rss - baseline > mem_limit_mb:
                _kill_tree(proc)
                status, reason = "mle", (f"memory cap {mem_limit_mb:g} MB exceeded (the "
                                         f"evaluation added {rss - baseline:.0f} MB to the "
                                         f"worker's {baseline:.0f} MB)")
                break
            try:
                proc.wait(timeout=_POLL_S)
            except subprocess.TimeoutExpired:
                pass
    elapsed = time.perf_counter() - t0
    tail = err_path.read_text(errors="replace")[-4000:] if err_path.exists() else ""
    progress = _read_progress(progress_path) if progress_path.exists() else {}
    baseline = progress.get("baseline_rss_mb", baseline)
    common = dict(elapsed_s=elapsed, max_rss_mb=peak, stderr_tail=tail,
                  baseline_rss_mb=baseline, progress=progress)
    if status is not None:
        return IsolatedOutcome(status, error=reason, **common)
    if resp_path.exists():
        resp = json.loads(resp_path.read_text())
        if resp.get("ok"):
            return IsolatedOutcome("ok", result=resp["result"], **common)
        return IsolatedOutcome(resp.get("kind", "fail"), error=resp.get("error"),
                               extra={"traceback": resp.get("traceback")}, **common)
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
    return IsolatedOutcome(kind, error=why, **common)
