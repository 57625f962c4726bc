"""Sweeps on a real Dask cluster on 127.0.0.1: same records as locally, a dead worker costs
nothing, a task that kills its worker twice is a fail record, a killed client resumes, meshes
travel as bytes.

Each test starts its own scheduler and two 1-thread workers (no mocks) and stops them.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.local_cluster import repo_env, start_local_cluster

REPO = Path(__file__).resolve().parent.parent
CASES = ["ring_spheres:n=2", "cube_sphere_sphere:res=8"]
EVALUATORS = ["manifold3d", "libigl"]

# Fields that say where, when or how fast a run went, not what it computed.
VOLATILE = {"run_id", "timestamp", "host", "worker", "machine", "libs", "git_commit", "wall_s",
            "convert_s", "warmup_s", "peak_mem_mb", "peak_rss_mb", "baseline_rss_mb", "phases",
            "cpus", "mesh_path"}


# --- functions the isolated worker processes call (module:function, see csgbench.harness.isolation)

def kill_my_parent() -> dict:
    """Kill the process that launched this isolated run: on a cluster, the Dask worker."""
    os.kill(os.getppid(), signal.SIGKILL)
    time.sleep(2)
    return {}


def copy_file(src: str, dst: str) -> dict:
    shutil.copyfile(src, dst)
    return {"dst": dst, "src_exists": os.path.exists(src)}


def square(x: int) -> dict:
    if x < 0:
        raise ValueError("negative")
    return {"x2": x * x}


# --- clusters

def _wait_workers(address: str, n: int, timeout: float = 90) -> None:
    from distributed import Client
    with Client(address, timeout="30s", set_as_default=False) as c:
        c.wait_for_workers(n, timeout=timeout)


def _stop(proc: subprocess.Popen, sig=signal.SIGTERM, wait: float = 30) -> None:
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, sig)
        proc.wait(timeout=wait)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=10)


@pytest.fixture
def dask_cli_cluster(tmp_path):
    """``dask scheduler`` and two ``dask worker --nthreads 1 --no-nanny`` processes, as on a
    real cluster; a task whose worker dies is run once more (allowed-failures 1)."""
    pytest.importorskip("distributed")
    sched_file = tmp_path / "scheduler.json"
    env = repo_env(DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1")
    log = open(tmp_path / "cluster.log", "wb")
    procs = [subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(sched_file)],
        env=env, stdout=log, stderr=log, start_new_session=True)]
    workers = {}
    try:
        deadline = time.time() + 60
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for i in range(2):
            workers[f"w{i}"] = subprocess.Popen(
                [sys.executable, "-m", "dask", "worker", address, "--nthreads", "1",
                 "--no-nanny", "--host", "127.0.0.1", "--no-dashboard", "--memory-limit", "0",
                 "--name", f"w{i}"],
                env=env, stdout=log, stderr=log, start_new_session=True)
        procs += workers.values()
        _wait_workers(address, 2)
        yield address, workers
    finally:
        for p in reversed(procs):
            _stop(p)
        log.close()


@pytest.fixture
def csgbench_local_cluster(tmp_path):
    """``csgbench cluster local --workers 2 --port 0`` (nannies restart dead workers)."""
    pytest.importorskip("distributed")
    proc, address, log = start_local_cluster(tmp_path, ["--workers", "2", "--port", "0"])
    try:
        assert address, log.read_text()[-3000:]
        _wait_workers(address, 2)
        yield address
    finally:
        _stop(proc, signal.SIGTERM, wait=60)
    assert "csgbench cluster: stopping" in log.read_text()


def _settings(out, **kw):
    from csgbench.harness.runner import RunSettings
    base = dict(out=out, repeat=2, timeout_s=120, warmup=0, reference=True)
    base.update(kw)
    return RunSettings(**base)


def _same_mesh(a, b) -> bool:
    """The same oriented triangles, by coordinates (some libraries' vertex and face orders
    vary from run to run)."""
    def canon(V, F):
        T = np.asarray(V)[np.asarray(F).reshape(-1, 3)]          # (n, 3 corners, 3)
        out = []
        for tri in T:  # rotate (keeps orientation) so the smallest corner comes first
            k = min(range(3), key=lambda i: tuple(tri[i]))
            out.append(np.roll(tri, -k, axis=0).ravel())
        out = np.array(out).reshape(-1, 9)
        return out[np.lexsort(out.T[::-1])]

    (Va, Fa, ua), (Vb, Fb, ub) = a, b
    return ua == ub and len(Fa) == len(Fb) and np.array_equal(canon(Va, Fa), canon(Vb, Fb))


def _comparable(records):
    out = {}
    for r in records:
        k = (r["case_spec"], r["evaluator"], r["repeat"])
        assert k not in out, f"run recorded twice: {k}"
        out[k] = {f: v for f, v in r.items() if f not in VOLATILE}
    return out


def _kill_a_busy_worker_mid_sweep(th, out, c, workers):
    """While the sweep thread ``th`` runs: once a record is in ``out``, SIGKILL a Dask worker
    that is running a task. Returns the killed worker's name (None if the sweep ended first)."""
    pids = c.run(os.getpid)
    by_pid = {p.pid: name for name, p in workers.items()}
    while th.is_alive():
        if out.exists() and out.read_text().strip():
            busy = [a for a, keys in c.processing().items() if keys]
            if busy:
                killed = by_pid[pids[busy[0]]]
                workers[killed].send_signal(signal.SIGKILL)
                workers[killed].wait(timeout=30)
                return killed
        time.sleep(0.05)
    return None


# --- tests

@pytest.mark.slow
@pytest.mark.timeout(600)
def test_dask_sweep_gives_the_local_records_and_survives_a_dead_worker(tmp_path, dask_cli_cluster,
                                                                       monkeypatch):
    from distributed import Client

    from csgbench.harness.records import read_records
    from csgbench.harness.runner import run_sweep
    from csgbench.harness.treeio import load_mesh
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    address, workers = dask_cli_cluster

    t0 = time.perf_counter()
    local = run_sweep(CASES, EVALUATORS, _settings(tmp_path / "local.jsonl"), progress=False)
    t_local = time.perf_counter() - t0

    out = tmp_path / "dask.jsonl"
    result, errors = {}, []

    def sweep():
        try:
            result["recs"] = run_sweep(CASES, EVALUATORS, _settings(
                out, executor="dask", scheduler=address), progress=False)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    t0 = time.perf_counter()
    th = threading.Thread(target=sweep)
    th.start()
    with Client(address, timeout="30s", set_as_default=False) as c:
        pids = c.run(os.getpid)
        killed = _kill_a_busy_worker_mid_sweep(th, out, c, workers)
        th.join(timeout=500)
        t_dask = time.perf_counter() - t0
        remaining = c.scheduler_info(n_workers=-1)["workers"]
    assert not errors, errors
    assert killed is not None, "the sweep ended before a worker could be killed"
    assert len(remaining) == 1

    on_disk = list(read_records(out))
    assert len(on_disk) == len(result["recs"]) == len(local) == len(CASES) * len(EVALUATORS) * 2
    assert all(r["status"] == "ok" for r in on_disk), [r.get("error") for r in on_disk]
    a, b = _comparable(local), _comparable(on_disk)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], (k, {f: (a[k].get(f), b[k].get(f)) for f in a[k].keys() | b[k].keys()
                                  if a[k].get(f) != b[k].get(f)})
    # which Dask worker ran it, on what host
    assert all(r["worker"] in pids and r["host"] for r in on_disk)
    # meshes came back as bytes and are the local ones
    local_by = {(r["case_spec"], r["evaluator"], r["repeat"]): r for r in local}
    for r in on_disk:
        if r["repeat"] == 0:
            mine = load_mesh(tmp_path / r["mesh_path"])
            theirs = load_mesh(tmp_path / local_by[(r["case_spec"], r["evaluator"], 0)]["mesh_path"])
            assert _same_mesh(mine, theirs), (r["case_spec"], r["evaluator"])
    assert len(list((tmp_path / "dask.refs").glob("*.npz"))) == len(CASES)
    print(f"\nwall time: local {t_local:.1f} s, dask (2 workers, one killed) {t_dask:.1f} s")


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_executor_files_dead_workers_and_a_killed_client(tmp_path, csgbench_local_cluster,
                                                         monkeypatch):
    from csgbench.harness.executors import DaskExecutor, LocalExecutor
    from csgbench.harness.records import read_records, run_key
    from csgbench.harness.runner import run_sweep
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    address = csgbench_local_cluster

    # The same interface locally and on Dask; on Dask each result says which worker ran it.
    with LocalExecutor(2) as lex, DaskExecutor(address) as dex:
        assert dex.resources == {"timing": 1} and dex.slots == 2
        for ex in (lex, dex):
            pending = [ex.submit("csgbench.harness.machine:machine_info", {}, timeout_s=60, key=i)
                       for i in range(3)]
            done = list(ex.as_completed(pending))
            assert sorted(d.key for d in done) == [0, 1, 2]
            assert all(d.outcome["status"] == "ok" and d.outcome["result"]["n_cpus"] for d in done)
            assert all(bool(d.where.get("worker")) == (ex is dex) for d in done)

        # Files go as bytes: the worker sees a temporary copy, the client gets the output.
        src, dst = tmp_path / "in.bin", tmp_path / "sub" / "out.bin"
        src.write_bytes(b"\x00mesh bytes\xff" * 100)
        d = dex.run("tests.test_distributed:copy_file", {"src": str(src), "dst": str(dst)},
                    timeout_s=60, in_files=("src",), out_files=("dst",))
        assert d.outcome["status"] == "ok", d.outcome
        assert dst.read_bytes() == src.read_bytes() and d.outcome["result"]["dst"] == str(dst)

        # Plain top-level functions (a sweep's task judged alone), with the worker that ran them.
        got = {d.key: d for d in dex.as_completed([dex.submit_function(square, (x,), key=x)
                                                   for x in (3, -1)])}
        assert got[3].outcome["result"]["x2"] == 9 and got[3].where["worker"]
        assert got[3].where["host"]
        assert "ValueError: negative" in got[-1].outcome["error"]

        # A task whose worker dies is run once more, then it is a fail with the reason.
        d = dex.run("tests.test_distributed:kill_my_parent", {}, timeout_s=60)
        assert d.outcome["status"] == "fail" and "worker died twice" in d.outcome["error"], d.outcome
    _wait_workers(address, 2)  # the nannies restarted them

    # A client killed mid-sweep: --resume finishes the sweep without running anything twice.
    out = tmp_path / "r.jsonl"
    cmd = [sys.executable, "-m", "csgbench.harness.cli", "run", "--case", CASES[0], "--evaluator",
           ",".join(EVALUATORS), "--repeat", "2", "--warmup", "0", "--no-progress",
           "--executor", "dask", "--scheduler", address, "--out", str(out)]
    client = subprocess.Popen(cmd, env=repo_env(), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.time() + 120
        while client.poll() is None and time.time() < deadline:
            if out.exists() and out.read_text().count("\n") >= 1:
                break
            time.sleep(0.05)
    finally:
        _stop(client, signal.SIGKILL)
    first = list(read_records(out))
    assert 1 <= len(first)
    run_sweep([CASES[0]], EVALUATORS, _settings(out, executor="dask", scheduler=address,
                                                resume=True), progress=False)
    recs = list(read_records(out))
    keys = [run_key(r) for r in recs]
    assert len(keys) == len(set(keys)) == len(EVALUATORS) * 2
    assert all(r["status"] == "ok" and r["worker"] for r in recs)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_identity_sweep_on_dask_matches_local_and_survives_a_dead_worker(tmp_path,
                                                                         dask_cli_cluster,
                                                                         monkeypatch):
    from distributed import Client

    from csgbench.harness.identities.sweep import IdentitySettings, run_identities
    from csgbench.harness.records import read_records
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    address, workers = dask_cli_cluster
    common = dict(laws=["idempotent_union", "commutative_intersection", "absorption_union"],
                  families=["primitives"], evaluators=["manifold3d", "libigl-nary"], seed=3,
                  count=1, timeout_s=300)
    t0 = time.perf_counter()
    local = run_identities(IdentitySettings(out=tmp_path / "local.jsonl", **common),
                           progress=False)
    t_local = time.perf_counter() - t0

    out = tmp_path / "dask.jsonl"
    errors: list = []

    def sweep():
        try:
            run_identities(IdentitySettings(out=out, executor="dask", scheduler=address, **common),
                           progress=False)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    th = threading.Thread(target=sweep)
    t0 = time.perf_counter()
    th.start()
    with Client(address, timeout="30s", set_as_default=False) as c:
        killed = _kill_a_busy_worker_mid_sweep(th, out, c, workers)
        th.join(timeout=800)
    t_dask = time.perf_counter() - t0
    assert not errors
    key = lambda r: (r["law"], r["family"], r["seed"], r["evaluator"])  # noqa: E731
    mine = {key(r): r["verdict"] for r in read_records(out)}
    theirs = {key(r): r["verdict"] for r in local}
    assert len(mine) == len(theirs) == 6
    assert mine == theirs
    print(f"\nidentity sweep wall time: local {t_local:.1f} s, dask {t_dask:.1f} s"
          f" (worker killed: {killed is not None})")


def test_task_folders_of_killed_workers_are_removed_and_live_ones_kept(tmp_path):
    from csgbench.harness.executors import remove_stale_task_dirs
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid now belongs to no process (a worker killed by SIGKILL)
    dead = tmp_path / f"csgbench-dask-{gone.pid}-abc"
    live = tmp_path / f"csgbench-dask-{os.getpid()}-def"
    other = tmp_path / "csgbench-dask-notapid"
    for d in (dead, live, other):
        d.mkdir()
        (d / "in-a.off").write_text("OFF\n")
    assert remove_stale_task_dirs(str(tmp_path)) == [str(dead)]
    assert not dead.exists() and live.exists() and other.exists()
