"""Records under faults: a torn last line, two writers, a changed input file, a killed worker,
memory measured from the worker's baseline, no worker folder left behind."""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from csgbench.harness.isolation import remove_stale_worker_folders, run_isolated
from csgbench.harness.records import (RUN_FIELDS, RecordsBusy, exclusive_records, quarantine_torn_line,
                             read_records)
from csgbench.harness.runner import RunSettings, run_sweep

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def _env(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _settings(out, **kw):
    kw.setdefault("timeout_s", 120)
    return RunSettings(out=out, repeat=1, warmup=0, reference=False, **kw)


def _mesh(path, m):
    m.export(path)
    return path.name


def test_a_torn_last_line_is_quarantined_before_appending(tmp_path):
    out = tmp_path / "r.jsonl"
    out.write_text('{"a": 1}\n{"b": 2}\n{"c": 3, "tor')
    assert quarantine_torn_line(out) == f"{out}.torn"
    assert out.read_text() == '{"a": 1}\n{"b": 2}\n'
    assert Path(f"{out}.torn").read_text() == '{"c": 3, "tor\n'
    # a whole record missing only its newline is kept and gets one
    out.write_text('{"a": 1}\n{"b": 2}')
    assert quarantine_torn_line(out) is None and out.read_text() == '{"a": 1}\n{"b": 2}\n'


def test_a_resumed_sweep_after_a_torn_line_loses_no_record(workdir):
    import pandas as pd
    out = workdir / "r.jsonl"
    case = "cube_sphere_sphere:res=8"
    run_sweep([case], ["manifold3d"], _settings(out), progress=False)
    with open(out, "a") as fh:
        fh.write('{"kind": "run", "case_spec": "x", "stat')   # killed mid-write
    recs = run_sweep([case, "cube_sphere_sphere:res=10"], ["manifold3d"],
                     _settings(out, resume=True), progress=False)
    assert len(recs) == 1
    assert len(pd.read_json(out, lines=True)) == 2
    assert Path(f"{out}.torn").exists()


def test_a_second_writer_says_so_and_stops(tmp_path):
    out = tmp_path / "r.jsonl"
    code = ("import sys, time; from csgbench.harness.records import exclusive_records\n"
            "with exclusive_records(sys.argv[1]):\n    print('locked', flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                              text=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(RecordsBusy, match=rf"pid {holder.pid}\); stopping"):
            with exclusive_records(out):
                pass
        # the CLI: one line, exit code 2, nothing written
        p = subprocess.run([sys.executable, "-m", "csgbench.harness.cli", "run", "--case",
                            "ring_spheres:n=3", "--evaluator", "manifold3d", "--out", str(out)],
                           capture_output=True, text=True, timeout=300,
                           env={**os.environ, "PYTHONPATH": str(REPO)})
        assert p.returncode == 2 and "being written by another csgbench process" in p.stderr
        assert "Traceback" not in p.stderr and not out.read_text()
    finally:
        holder.kill()
        holder.wait()
    with exclusive_records(out):  # released when its holder died
        pass


def test_resume_reruns_a_case_whose_file_changed(workdir):
    _mesh(workdir / "a.obj", trimesh.creation.box())
    _mesh(workdir / "b.obj", trimesh.creation.icosphere(1))
    out = workdir / "r.jsonl"
    spec = "files:tree=a.obj * b.obj"
    first = run_sweep([spec], ["manifold3d"], _settings(out), progress=False)
    again = run_sweep([spec], ["manifold3d"], _settings(out, resume=True), progress=False)
    assert [r["status"] for r in first] == ["ok"] and again == []
    _mesh(workdir / "a.obj", trimesh.creation.box(extents=(3, 3, 3)))
    third = run_sweep([spec], ["manifold3d"], _settings(out, resume=True), progress=False)
    assert len(third) == 1 and third[0]["inputs_sha256"] != first[0]["inputs_sha256"]
    assert third[0]["volume"] != pytest.approx(first[0]["volume"])


def test_retry_failed_reruns_a_killed_worker(workdir):
    out = workdir / "r.jsonl"
    case = "cube_sphere_sphere:res=8"
    # a worker that dies: the evaluator kills its own process
    ev = "tests.bad_evaluators:Crash"
    recs = run_sweep([case], [ev], _settings(out), progress=False)
    assert recs[0]["status"] == "fail" and recs[0]["error"].startswith("worker crashed with")
    assert run_sweep([case], [ev], _settings(out, resume=True), progress=False) == []
    again = run_sweep([case], [ev], _settings(out, resume=True, retry_failed=True),
                      progress=False)
    assert len(again) == 1 and again[0]["retry_of"] == recs[0]["run_id"]
    from csgbench.harness.report.load import load_results
    assert len(load_results([out]).runs) == 1  # the retry replaces the crashed run


def test_every_record_carries_every_field_and_a_tle_its_sizes(workdir):
    out = workdir / "r.jsonl"
    recs = run_sweep(["cube_sphere_sphere:res=8"], ["tests.bad_evaluators:Hang"],
                     _settings(out, timeout_s=3), progress=False)
    (r,) = recs
    assert r["status"] == "tle"
    assert set(RUN_FIELDS) <= set(r)
    assert r["n_primitives"] == 3 and r["tris_in"] and r["faces_total"] == r["tris_in"]


def test_the_memory_cap_counts_the_evaluation_not_the_worker(workdir):
    out = workdir / "r.jsonl"
    # a cap below what the worker's interpreter and libraries take before the evaluation
    (r,) = run_sweep(["cube_sphere_sphere:res=8"], ["manifold3d"],
                     _settings(out, mem_limit_mb=20), progress=False)
    assert r["status"] == "ok", r["error"]
    assert r["peak_mem_mb"] < 20 < r["baseline_rss_mb"]
    assert r["peak_rss_mb"] == pytest.approx(r["baseline_rss_mb"] + r["peak_mem_mb"])
    # and an evaluation that takes more is stopped, its record saying by how much
    (h,) = run_sweep(["cube_sphere_sphere:res=8"], ["tests.bad_evaluators:Hog"],
                     _settings(out, mem_limit_mb=100), progress=False)
    assert h["status"] == "mle" and "the evaluation added" in h["error"]
    assert 100 < h["peak_mem_mb"] < h["peak_rss_mb"] and h["n_primitives"] == 3


def _worker_folders_of(pid: int) -> list[Path]:
    """The worker folders a parent process ``pid`` made (owner.json), among all on the machine:
    other csgbench runs there make and remove their own meanwhile."""
    found = []
    for p in Path(tempfile.gettempdir()).glob("csgbench-worker-*"):
        try:
            if json.loads((p / "owner.json").read_text())["pid"] == pid:
                found.append(p)
        except (OSError, ValueError, KeyError):
            continue  # another run's folder, being made or removed
    return found


def test_worker_folders_are_removed_after_a_killed_worker_and_a_killed_parent(tmp_path):
    before = set(Path(tempfile.gettempdir()).glob("csgbench-worker-*"))
    out = run_isolated("os:abort", {}, timeout_s=60)
    assert out.status == "fail" and "SIGABRT" in out.error
    assert _worker_folders_of(os.getpid()) == []
    # a parent killed with SIGKILL leaves its folder; the next sweep removes it
    code = ("from csgbench.harness.isolation import run_isolated\n"
            "run_isolated('time:sleep', {'secs': 60}, timeout_s=120)")
    parent = subprocess.Popen([sys.executable, "-c", code],
                              env={**os.environ, "PYTHONPATH": str(REPO)})
    for _ in range(200):
        mine = [p for p in _worker_folders_of(parent.pid) if p not in before]
        if mine:
            break
        time.sleep(0.05)
    assert mine
    parent.kill()
    parent.wait()
    time.sleep(0.5)
    assert mine[0].exists()
    assert str(mine[0]) in remove_stale_worker_folders()
    assert not mine[0].exists()


def test_an_evaluator_crashing_on_bad_input_does_not_hide_the_defect(workdir):
    box = trimesh.creation.box()
    _mesh(workdir / "open.obj", trimesh.Trimesh(box.vertices, box.faces[1:], process=False))
    _mesh(workdir / "b.obj", trimesh.creation.icosphere(1))
    (r,) = run_sweep(["files:tree=open.obj + b.obj"], ["tests.bad_evaluators:Crash"],
                     _settings(workdir / "r.jsonl"), progress=False)
    assert r["status"] == "invalid_input" and r["input_check"] == "closed"
    assert r["error"] == "primitive 0 'open.obj': not closed, 3 boundary edges"
    assert r["evaluator_status"] == "fail" and "worker crashed with SIGSEGV" in r["evaluator_error"]
