"""Where a sweep's isolated calls run: on this machine, or on a Dask cluster.

Every sweep (:mod:`csgbench.harness.sweep`: benchmark runs, identity verdicts, random trees) hands its
work out as *isolated calls*:
a ``"module:function"`` and its JSON-able keyword arguments, run by
:func:`csgbench.harness.isolation.run_isolated` in a fresh worker process with a time limit, a memory
cap and crash containment. An executor decides which machine launches that process:

* :class:`LocalExecutor` - this machine, ``jobs`` at once (the harness's own behaviour);
* :class:`DaskExecutor` - the workers of a running Dask scheduler. Each Dask task is
  :func:`run_on_worker`, a top-level function that calls ``run_isolated`` *on the Dask
  worker*, so limits and crash containment are the same as locally; a task lost with a dead
  worker is run again once (see :class:`DaskExecutor`), then reported as a ``fail`` outcome.

The interface, the same for both::

    with make_executor("dask", scheduler="tcp://127.0.0.1:8786") as ex:
        pending = [ex.submit("pkg.mod:fn", {"seed": s}, timeout_s=60, key=s) for s in seeds]
        for done in ex.as_completed(pending):      # in completion order
            done.key, done.outcome["status"], done.where.get("host")
        done = ex.run("pkg.mod:fn", {...})         # one call, blocking (thread-safe)

``submit_function(fn, args, key=...)`` runs a plain top-level function instead (in the Dask
worker's own process, not isolated: for a task function that itself makes isolated calls, such
as a sweep's task judged alone, :meth:`csgbench.harness.sweep.TaskDefinition.alone`); its return value
is ``outcome["result"]``.

``done.outcome`` is :class:`~csgbench.harness.isolation.IsolatedOutcome` as a dict (``done.isolated()``
gives the object back); ``done.where`` says what ran it: ``{}`` locally, else ``host``,
``worker`` (the Dask worker's address), ``machine``, ``libs`` and ``git_commit`` of the worker.

Files. A call may read or write files named by its keyword arguments. A cluster need not share
a file system, so the names of those arguments are declared: ``in_files`` (the client's file is
sent as bytes and written to a temporary file on the worker, whose path replaces the argument)
and ``out_files`` (the call writes to a temporary path on the worker; the bytes come back and
are written to the client's path; a top-level string of the result equal to the temporary path
is replaced by the client's path). Locally, and with ``DaskExecutor(shared_fs=True)``, paths
are passed through unchanged.
"""
from __future__ import annotations

import logging
import os
import shutil
import tempfile
import threading
import uuid
from concurrent.futures import CancelledError, ThreadPoolExecutor
from concurrent.futures import as_completed as _futures_as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

from .isolation import IsolatedOutcome, run_isolated

__all__ = ["Completed", "Pending", "Executor", "LocalExecutor", "DaskExecutor", "make_executor",
           "run_on_worker", "remove_stale_task_dirs"]

log = logging.getLogger("csgbench")


@dataclass
class Completed:
    """One finished isolated call."""
    key: Any
    outcome: dict                      # IsolatedOutcome as a dict
    where: dict = field(default_factory=dict)  # {} locally; host, worker, machine, ... on Dask

    def isolated(self) -> IsolatedOutcome:
        return IsolatedOutcome(**self.outcome)


@dataclass
class Pending:
    """A submitted call: pass it back to the executor's :meth:`Executor.as_completed`."""
    key: Any
    future: Any                        # concurrent.futures.Future or distributed.Future
    request: dict = field(repr=False, default_factory=dict)


def _failed(error: str, **extra) -> dict:
    return asdict(IsolatedOutcome("fail", error=error, extra=extra))


class Executor:
    """Runs isolated calls somewhere. Subclasses: :class:`LocalExecutor`, :class:`DaskExecutor`."""
    kind = "?"

    @property
    def slots(self) -> int:
        """How many calls run at once (right now)."""
        raise NotImplementedError

    def submit(self, call: str, kwargs: dict, *, timeout_s: float | None = None,
               mem_limit_mb: float | None = None, cpus: list[int] | None = None,
               key: Any = None, in_files: Iterable[str] = (),
               out_files: Iterable[str] = ()) -> Pending:
        raise NotImplementedError

    def submit_function(self, fn, args: tuple = (), *, key: Any = None) -> Pending:
        """``fn(*args)`` - a top-level function of picklable arguments - on a worker thread (not
        in an isolated process: ``fn`` must not crash or hang; it may make isolated calls)."""
        raise NotImplementedError

    def as_completed(self, pending: Iterable[Pending]) -> Iterator[Completed]:
        raise NotImplementedError

    def run(self, call: str, kwargs: dict, **kw) -> Completed:
        """One call, waiting for its end (safe to use from several threads at once)."""
        p = self.submit(call, kwargs, **kw)
        return next(iter(self.as_completed([p])))

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ----------------------------------------------------------------------------- local

class LocalExecutor(Executor):
    """``jobs`` isolated calls at once on this machine, each from a thread of a pool."""
    kind = "local"

    def __init__(self, jobs: int = 1) -> None:
        self.jobs = max(1, int(jobs or 1))
        self._pool: ThreadPoolExecutor | None = None
        self._lock = threading.Lock()

    @property
    def slots(self) -> int:
        return self.jobs

    def _get_pool(self) -> ThreadPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=self.jobs,
                                                thread_name_prefix="csgbench-local")
            return self._pool

    def submit(self, call, kwargs, *, timeout_s=None, mem_limit_mb=None, cpus=None, key=None,
               in_files=(), out_files=()) -> Pending:
        fut = self._get_pool().submit(run_isolated, call, kwargs, timeout_s=timeout_s,
                                      mem_limit_mb=mem_limit_mb, cpus=cpus)
        return Pending(key, fut)

    def submit_function(self, fn, args=(), *, key=None) -> Pending:
        return Pending(key, self._get_pool().submit(_call_function, fn, tuple(args), False))

    def as_completed(self, pending):
        by_future = {p.future: p for p in pending}
        for fut in _futures_as_completed(by_future):
            p = by_future[fut]
            try:
                res = fut.result()
                yield (Completed(p.key, res["outcome"]) if isinstance(res, dict) and res.get(
                    "_function") else Completed(p.key, asdict(res)))
            except Exception as exc:  # run_isolated does not raise for what the worker does
                yield Completed(p.key, _failed(f"harness error: {type(exc).__name__}: {exc}"))

    def run(self, call, kwargs, *, timeout_s=None, mem_limit_mb=None, cpus=None, key=None,
            in_files=(), out_files=()) -> Completed:
        # In the calling thread, exactly as the harness always ran its calls.
        out = run_isolated(call, kwargs, timeout_s=timeout_s, mem_limit_mb=mem_limit_mb, cpus=cpus)
        return Completed(key, asdict(out))

    def close(self) -> None:
        with self._lock:
            if self._pool is not None:
                self._pool.shutdown(wait=True, cancel_futures=True)
                self._pool = None


# ----------------------------------------------------------------------------- Dask

def _where() -> dict:
    """What machine and worker this is (on a Dask worker)."""
    from .machine import environment
    try:
        from distributed import get_worker
        address = get_worker().address
    except (ImportError, ValueError):
        address = None
    return {**environment(), "worker": address}


_TASK_DIR_PREFIX = "csgbench-dask-"


def remove_stale_task_dirs(parent: str | None = None) -> list[str]:
    """Delete the task folders of worker processes that are gone; the removed paths.

    A task folder is named after the pid of the Dask worker process that made it, because a
    worker killed by SIGKILL (the OOM killer, a cluster's hard stop) never runs the ``finally``
    that removes it, and its shipped meshes would pile up in the temporary folder.
    """
    parent = parent or tempfile.gettempdir()
    removed = []
    for name in os.listdir(parent):
        pid = name[len(_TASK_DIR_PREFIX):].split("-", 1)[0]
        if not name.startswith(_TASK_DIR_PREFIX) or not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
            continue  # that worker still runs
        except ProcessLookupError:
            pass
        except PermissionError:
            continue  # another user's live process
        path = os.path.join(parent, name)
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def run_on_worker(call: str, kwargs: dict, timeout_s: float | None = None,
                  mem_limit_mb: float | None = None, cpus: list[int] | None = None,
                  in_files: dict | None = None, out_files: dict | None = None) -> dict:
    """The Dask task: :func:`run_isolated` on the worker, with files shipped as bytes.

    ``in_files`` maps an argument name to ``(bytes, suffix)``: written to a temporary file whose
    path becomes the argument. ``out_files`` maps an argument name to a suffix: the argument
    becomes a temporary path, and the bytes found there after the call are returned.
    """
    remove_stale_task_dirs()
    tmp = tempfile.mkdtemp(prefix=f"{_TASK_DIR_PREFIX}{os.getpid()}-")
    try:
        kwargs = dict(kwargs)
        paths: dict[str, str] = {}
        for name, (data, suffix) in (in_files or {}).items():
            p = os.path.join(tmp, f"in-{name}{suffix}")
            with open(p, "wb") as fh:
                fh.write(data)
            kwargs[name] = p
        for name, suffix in (out_files or {}).items():
            paths[name] = kwargs[name] = os.path.join(tmp, f"out-{name}{suffix}")
        out = run_isolated(call, kwargs, timeout_s=timeout_s, mem_limit_mb=mem_limit_mb,
                           cpus=cpus)
        files = {}
        for name, p in paths.items():
            if os.path.exists(p):
                with open(p, "rb") as fh:
                    files[name] = fh.read()
        return {"outcome": asdict(out), "files": files, "paths": paths, "where": _where()}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _call_function(fn, args: tuple, where: bool = True) -> dict:
    """A plain function's call as an outcome (the Dask task of ``submit_function``)."""
    import time
    import traceback
    t0 = time.perf_counter()
    try:
        out = asdict(IsolatedOutcome("ok", result=fn(*args)))
    except Exception as exc:  # noqa: BLE001 - reported as the outcome
        out = asdict(IsolatedOutcome("fail", error=f"{type(exc).__name__}: {exc}",
                                     extra={"traceback": traceback.format_exc(limit=12)}))
    out["elapsed_s"] = time.perf_counter() - t0
    return {"_function": True, "outcome": out, "files": {}, "paths": {},
            "where": _where() if where else {}}


_TIMES = {1: "once", 2: "twice"}


def scheduler_workers(client) -> dict:
    """Every worker of the client's scheduler: address -> info (host, nthreads, resources)."""
    try:
        info = client.scheduler_info(n_workers=-1)  # newer distributed lists only 5 by default
    except TypeError:
        info = client.scheduler_info()
    return dict(info.get("workers", {}))


class DaskExecutor(Executor):
    """Isolated calls on the workers of a running Dask scheduler at ``address``.

    * One timed call per worker thread: start workers with ``--nthreads 1`` (then each worker
      runs one isolated process at a time), or give them ``--resources timing=1``. With
      ``resources="auto"`` (default) every call asks for ``{"timing": 1}`` when all workers
      advertise that resource, and a warning names workers with several threads otherwise.
    * Lost workers: the *scheduler* re-runs a task whose worker died, up to its
      ``distributed.scheduler.allowed-failures`` times (Dask's default 3; ``csgbench cluster
      local`` sets 1, i.e. one retry; for your own scheduler set
      ``DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=1``). Past that the call completes as a
      ``fail`` outcome "worker died twice ...". ``retries`` re-runs a task that *raised* on
      the worker (the task itself never raises for what the evaluated code does).
    * A lost scheduler or connection is raised, not recorded: rerun with ``--resume``.
    """
    kind = "dask"

    def __init__(self, address: str | None, *, retries: int = 1, resources: dict | str | None = "auto",
                 shared_fs: bool = False, connect_timeout: str = "30s") -> None:
        from distributed import Client
        from .selection import UsageError
        address = address or os.environ.get("DASK_SCHEDULER_ADDRESS")
        if not address:
            raise UsageError("the dask executor needs a scheduler address (--scheduler "
                             "tcp://HOST:8786); start one with `csgbench cluster local`")
        self.address = address
        self.retries = retries
        self.shared_fs = shared_fs
        from .cluster_tls import security_from_env
        sec = security_from_env()  # --tls DIR: only holders of the cluster's CA connect
        if address.startswith("tls://") and sec is None:
            raise UsageError(f"the scheduler {address} speaks TLS: give --tls DIR (the folder "
                             "of `csgbench cluster certs`)")
        self.client = Client(address, timeout=connect_timeout, set_as_default=False,
                             **({"security": sec} if sec is not None else {}))
        workers = self.workers()
        if resources == "auto":
            resources = ({"timing": 1} if workers and all(
                "timing" in (w.get("resources") or {}) for w in workers.values()) else None)
        self.resources = resources or None
        if self.resources is None:
            many = [f"{a} ({w.get('nthreads')} threads)" for a, w in workers.items()
                    if (w.get("nthreads") or 1) > 1]
            if many:
                log.warning("Dask workers running several tasks at once disturb each other's "
                            "timings; start them with --nthreads 1 or --resources timing=1: %s",
                            ", ".join(many))

    def workers(self) -> dict:
        """Address -> the scheduler's info (``host``, ``nthreads``, ``resources``, ...)."""
        return scheduler_workers(self.client)

    @property
    def slots(self) -> int:
        ws = self.workers().values()
        if self.resources:
            return max(1, int(sum((w.get("resources") or {}).get("timing", 0) for w in ws)))
        return max(1, sum(int(w.get("nthreads") or 1) for w in ws))

    def submit(self, call, kwargs, *, timeout_s=None, mem_limit_mb=None, cpus=None, key=None,
               in_files=(), out_files=()) -> Pending:
        ins: dict[str, tuple[bytes, str]] = {}
        outs: dict[str, str] = {}
        local_paths: dict[str, str] = {}
        if not self.shared_fs:
            for name in in_files:
                p = kwargs.get(name)
                if p and os.path.isfile(p):
                    ins[name] = (Path(p).read_bytes(), Path(p).suffix)
            for name in out_files:
                p = kwargs.get(name)
                if p:
                    outs[name] = Path(p).suffix
                    local_paths[name] = str(p)
        fn = call.rpartition(":")[2] or "call"
        task_key = f"csgbench-{fn}-{uuid.uuid4().hex}"   # unique: never merged with another
        fut = self.client.submit(run_on_worker, call, kwargs, timeout_s, mem_limit_mb, cpus,
                                 ins, outs, key=task_key, pure=False, retries=self.retries,
                                 resources=self.resources)
        return Pending(key, fut, {"call": call, "local_paths": local_paths})

    def submit_function(self, fn, args=(), *, key=None) -> Pending:
        name = getattr(fn, "__name__", "function")
        fut = self.client.submit(_call_function, fn, tuple(args), key=f"csgbench-{name}-"
                                 f"{uuid.uuid4().hex}", pure=False, retries=self.retries,
                                 resources=self.resources)
        return Pending(key, fut, {"call": name, "local_paths": {}})

    def _collect(self, p: Pending) -> Completed:
        from distributed import KilledWorker
        try:
            res = p.future.result()
        except KilledWorker as exc:
            n = (exc.allowed_failures + 1) if exc.allowed_failures is not None else None
            last = getattr(exc.last_worker, "address", exc.last_worker)
            times = _TIMES.get(n, f"{n} times") if n else "repeatedly"
            return Completed(p.key, _failed(f"worker died {times} while running it "
                                            f"(last: {last}; Dask KilledWorker)"),
                             {"worker": last, "host": getattr(exc.last_worker, "host", None)})
        except (CancelledError, OSError, TimeoutError):
            raise  # the scheduler or the connection is gone (or the client closed): resume later
        except Exception as exc:
            return Completed(p.key, _failed(f"Dask task raised {type(exc).__name__}: {exc}"))
        outcome = res["outcome"]
        for name, data in res.get("files", {}).items():
            dest = Path(p.request["local_paths"][name])
            dest.parent.mkdir(parents=True, exist_ok=True)
            tmp = dest.with_name(dest.name + ".part")
            tmp.write_bytes(data)
            os.replace(tmp, dest)
        result = outcome.get("result")
        if isinstance(result, dict):
            back = {res["paths"][n]: p.request["local_paths"][n] for n in res.get("paths", {})}
            for k, v in list(result.items()):
                if isinstance(v, str) and v in back:
                    result[k] = back[v] if os.path.exists(back[v]) else None
        return Completed(p.key, outcome, res.get("where") or {})

    def as_completed(self, pending):
        from distributed import as_completed as dask_as_completed
        pending = list(pending)
        by_key = {p.future.key: p for p in pending}
        for fut in dask_as_completed([p.future for p in pending], loop=self.client.loop):
            yield self._collect(by_key[fut.key])

    def run(self, call, kwargs, **kw) -> Completed:
        return self._collect(self.submit(call, kwargs, **kw))

    def close(self) -> None:
        try:
            self.client.close()
        except Exception:
            pass


def make_executor(kind: str = "local", *, jobs: int = 1, scheduler: str | None = None,
                  **dask_options) -> Executor:
    """``LocalExecutor(jobs)`` or ``DaskExecutor(scheduler, **dask_options)``."""
    if kind == "local":
        return LocalExecutor(jobs)
    if kind == "dask":
        return DaskExecutor(scheduler, **dask_options)
    raise ValueError(f"unknown executor {kind!r} (local or dask)")
