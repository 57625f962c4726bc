"""Sweeps on a Dask cluster (``--executor dask --scheduler ADDR``) and ``csgbench cluster``.

The benchmark sweep keeps its own logic (references, settled runs, records, ``--resume``) on
the client; only the isolated calls go to the cluster, through
:class:`harness.executors.DaskExecutor`. Records are appended to the results file on the
client as each run ends, with the ``host`` (and ``worker`` address, ``machine``, ``libs``,
``git_commit``) of the Dask worker that ran it. Meshes (saved outputs, references) travel as
bytes, so the workers need no shared file system; they need the same repository and
environment (``pip install -e .`` of the same commit) on each machine.

``csgbench cluster local --workers 2`` starts a scheduler and workers on this machine and
waits; ``csgbench cluster info --scheduler ADDR`` lists the workers of a scheduler.
"""
from __future__ import annotations

import logging
import signal
import sys
import time
from concurrent.futures import CancelledError, ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Callable

from .executors import DaskExecutor, Executor, scheduler_workers

__all__ = ["run_tasks_dask", "run_tasks_with", "run_identity_tasks_dask", "run_function_tasks",
           "add_cluster_parser"]

log = logging.getLogger("csgbench")


def _interleave_cases(todo: list) -> list:
    """Round-robin over cases, so that several cases' references are computed at once."""
    groups: dict[str, list] = {}
    for t in todo:
        groups.setdefault(t.case_spec, []).append(t)
    out, queues = [], list(groups.values())
    while queues:
        for q in queues:
            out.append(q.pop(0))
        queues = [q for q in queues if q]
    return out


def run_tasks_with(sweep, todo: list, on_record: Callable[[dict], None], executor: Executor,
                   in_flight: int | None = None) -> None:
    """Run the benchmark sweep's tasks with their isolated calls on ``executor``.

    Each task runs :meth:`_Sweep.run_task` in a client thread that waits for its calls, so
    the reference of a case, the settled runs and the record writing work as locally.
    ``in_flight`` tasks at once (default: twice the executor's slots, at least ``--jobs``):
    the extra ones wait in the scheduler's queue, ready for a free worker.
    """
    if not todo:
        return
    n = in_flight or max(int(sweep.s.jobs or 1), 2 * executor.slots)
    n = max(1, min(n, len(todo), 256))
    previous = getattr(sweep, "executor", None)
    sweep.executor = executor
    pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="csgbench-dask")
    try:
        futs = [pool.submit(sweep.run_task, t, on_record) for t in _interleave_cases(todo)]
        for f in as_completed(futs):
            f.result()
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        executor.close()  # waiting threads get CancelledError instead of hanging
        raise
    finally:
        pool.shutdown(wait=True)
        sweep.executor = previous


def run_tasks_dask(sweep, todo: list, on_record: Callable[[dict], None]) -> None:
    """The ``--executor dask`` path of :func:`harness.runner.run_sweep`."""
    with DaskExecutor(sweep.s.scheduler) as ex:
        ws = ex.workers()
        log.info("dask: %d workers on %s (%d timed runs at once)", len(ws),
                 ", ".join(sorted({str(w.get("host")) for w in ws.values()})), ex.slots)
        if not ws:
            log.warning("dask scheduler %s has no workers yet: tasks wait for one", ex.address)
        try:
            run_tasks_with(sweep, todo, on_record, ex)
        except (CancelledError, OSError, TimeoutError) as exc:
            raise RuntimeError(f"lost the Dask scheduler {ex.address} ({type(exc).__name__}: "
                               f"{exc}); the runs that ended are in {sweep.out}: run the same "
                               "command with --resume to do the rest") from exc


# Fields of a record that say which machine ran it; a worker's replace the client's.
WHERE_FIELDS = ("host", "worker", "machine", "libs", "git_commit")


def run_function_tasks(fn, tasks: list, args_of: Callable, executor: Executor,
                       record: Callable[[object, dict], None], on_error: Callable) -> None:
    """``fn(*args_of(task))`` for every task on ``executor``, in completion order.

    ``record(task, result)`` gets each result (a dict; the worker's ``host``, ``worker``,
    ``machine``, ... added on Dask); a task whose call failed - its worker died twice, or
    ``fn`` raised - gets ``record(task, on_error(task, reason))`` instead.
    """
    pending = [executor.submit_function(fn, args_of(t), key=i) for i, t in enumerate(tasks)]
    for done in executor.as_completed(pending):
        t = tasks[done.key]
        o = done.outcome
        rec = o["result"] if o["status"] == "ok" and isinstance(o.get("result"), dict) else \
            on_error(t, o.get("error") or f"task ended with status {o['status']}")
        for k in WHERE_FIELDS:
            if done.where.get(k) is not None:
                rec[k] = done.where[k]
        record(t, rec)


def run_identity_tasks_dask(todo: list[dict], config: dict, scheduler: str | None,
                            record: Callable[[dict], None]) -> None:
    """The ``--executor dask`` path of the identity sweep (called by
    :func:`harness.identities.sweep._run_dask`): :func:`run_identity_task` on the workers.

    Each task runs on one worker thread (its isolated calls one after another); its work folder
    and failure folders are paths in ``config``, so they must be on a file system shared by
    the workers and the client (the local cluster shares this machine's).
    """
    from .identities.sweep import run_identity_task

    def on_error(task: dict, reason: str) -> dict:
        return {"kind": "identity", "id": None, "law": task["law"], "family": task["family"],
                "seed": int(task["seed"]), "evaluator": task["evaluator"],
                "tol": config.get("tol"), "verdict": "error", "reason": reason,
                "harness_error": reason}

    with DaskExecutor(scheduler, shared_fs=True) as ex:
        run_function_tasks(run_identity_task, todo, lambda t: (t, config), ex,
                           lambda t, rec: record(rec), on_error)


# ----------------------------------------------------------------------------- CLI

def cmd_cluster_local(args) -> int:
    import dask
    # A task whose worker dies is run again once, then reported ("worker died twice").
    dask.config.set({"distributed.scheduler.allowed-failures": args.allowed_failures})
    from distributed import LocalCluster
    tls = {}
    if args.tls:
        from .cluster_tls import security
        tls = {"security": security(args.tls), "protocol": "tls"}
    elif args.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"csgbench cluster: WARNING: listening on {args.host} without --tls: anyone who "
              "reaches this port can run any code on these workers", file=sys.stderr, flush=True)
    cluster = LocalCluster(**tls,
        n_workers=args.workers, threads_per_worker=args.threads_per_worker, processes=True,
        host=args.host, scheduler_port=args.port, dashboard_address=args.dashboard,
        # each worker runs one timed (isolated) run at a time, whatever its thread count
        resources={"timing": 1},
        # the isolated runs have their own memory cap; Dask's would count only the worker
        memory_limit=0)
    address = cluster.scheduler_address
    print(f"csgbench cluster: scheduler {address}, {args.workers} workers "
          f"({args.threads_per_worker} thread(s) each, one timed run at a time)", flush=True)
    print(f"  csgbench run --case ... --executor dask --scheduler {address} "
          + (f"--tls {args.tls} " if args.tls else "") + "--out ...", flush=True)
    if args.dashboard:
        print(f"  dashboard: {cluster.dashboard_link}", flush=True)
    print("Ctrl-C stops it.", flush=True)

    def _stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _stop)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        print("csgbench cluster: stopping", flush=True)
        cluster.close()
    return 0


def cmd_cluster_info(args) -> int:
    from distributed import Client
    extra = {}
    if args.tls:
        from .cluster_tls import security
        extra["security"] = security(args.tls)
    with Client(args.scheduler, timeout="20s", set_as_default=False, **extra) as client:
        ws = scheduler_workers(client)
        print(f"{args.scheduler}: {len(ws)} workers")
        for addr, w in sorted(ws.items()):
            print(f"  {addr}  host={w.get('host')} nthreads={w.get('nthreads')} "
                  f"resources={w.get('resources') or {}}")
    return 0


def cmd_cluster_certs(args) -> int:
    from .cluster_tls import CA, CERT, KEY, make_certs
    d = make_certs(args.out, args.host, args.days)
    print(f"csgbench cluster certs: {d / CA}, {d / CERT}, {d / KEY} (valid for localhost, "
          f"127.0.0.1{''.join(', ' + h for h in args.host)}; keys readable by you only)")
    print(f"  scheduler: dask scheduler --host ADDRESS --tls-ca-file {d / CA} --tls-cert "
          f"{d / CERT} --tls-key {d / KEY}")
    print(f"  workers:   dask worker tls://ADDRESS:8786 --nthreads 1 --resources timing=1 "
          f"--tls-ca-file {d / CA} --tls-cert {d / CERT} --tls-key {d / KEY}")
    print(f"  client:    csgbench run ... --executor dask --scheduler tls://ADDRESS:8786 "
          f"--tls {d}")
    return 0


def add_cluster_parser(subparsers) -> None:
    p = subparsers.add_parser("cluster", help="Dask clusters for --executor dask")
    sub = p.add_subparsers(dest="cluster_command", required=True)

    q = sub.add_parser("local", help="a scheduler and N workers on this machine; waits for Ctrl-C")
    q.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    q.add_argument("--port", type=int, default=8786, help="scheduler port (0: any free one)")
    q.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    q.add_argument("--threads-per-worker", type=int, default=1,
                   help="threads per worker (default 1; timed runs stay one per worker)")
    q.add_argument("--allowed-failures", type=int, default=1,
                   help="times a task is re-run after its worker died (default 1)")
    q.add_argument("--dashboard", default=None,
                   help="dashboard address, e.g. :8787 (needs bokeh; default: none)")
    q.set_defaults(fn=cmd_cluster_local)

    q.add_argument("--tls", default=None, metavar="DIR",
                   help="TLS with the certificates of `csgbench cluster certs` (scheduler "
                        "address tls://...): only holders of the cluster's CA may connect")
    q = sub.add_parser("info", help="the workers of a running scheduler")
    q.add_argument("--scheduler", required=True, help="scheduler address, tcp://HOST:PORT")
    q.add_argument("--tls", default=None, metavar="DIR", help="the folder of `cluster certs`")
    q.set_defaults(fn=cmd_cluster_info)

    q = sub.add_parser("certs", help="a CA and a certificate for the cluster's TLS (--tls DIR)")
    q.add_argument("--out", required=True, type=Path, help="folder to write them to")
    q.add_argument("--host", action="append", default=[],
                   help="a name or address of a cluster machine (repeat; loopback included)")
    q.add_argument("--days", type=int, default=365)
    q.set_defaults(fn=cmd_cluster_certs)


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use: csgbench cluster local|info")
