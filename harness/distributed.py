"""``csgbench cluster``: Dask clusters for the sweeps' ``--executor dask --scheduler ADDR``.

Every sweep (:mod:`csgbench.harness.sweep`) keeps its logic (references, settled runs, records,
``--resume``) on the client; only the isolated calls go to the cluster, through
:class:`csgbench.harness.executors.DaskExecutor`. Records are appended to the results file on the
client as each task ends, with the ``host`` (and ``worker`` address, ``machine``, ``libs``,
``git_commit``) of the Dask worker that ran it. The benchmark's meshes (saved outputs,
references) travel as bytes, so its workers need no shared file system; the identity and
random-tree sweeps' workers share the client's work and failure folders. Every machine needs
the same repository and environment (``pip install -e .`` of the same commit).

``csgbench cluster local --workers 2`` starts a scheduler and workers on this machine and
waits; ``csgbench cluster info --scheduler ADDR`` lists the workers of a scheduler.
"""
from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from .executors import scheduler_workers

__all__ = ["add_cluster_parser"]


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
