"""Sweeps: records appended as runs end, resume, limits contained, required fields."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from csgbench.harness.records import RUN_FIELDS, read_records
from csgbench.harness.runner import RunSettings, run_sweep, sweep_tasks

REPO = Path(__file__).resolve().parent.parent
CASE = "cube_sphere_sphere:res=8"


@pytest.fixture(autouse=True)
def _worker_path(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))


def _settings(out, **kw):
    base = dict(out=out, repeat=2, timeout_s=60, warmup=0, reference=False)
    base.update(kw)
    return RunSettings(**base)


def test_records_have_every_field_and_limits_are_contained(tmp_path):
    out = tmp_path / "r.jsonl"
    evs = ["manifold3d", "tests.bad_evaluators:Hang", "tests.bad_evaluators:Crash"]
    recs = run_sweep([CASE], evs, _settings(out, timeout_s=4), progress=False)
    on_disk = list(read_records(out))
    assert len(on_disk) == len(recs)
    by = {}
    for r in on_disk:
        by.setdefault(r["evaluator"], []).append(r)
    assert [r["status"] for r in by["manifold3d"]] == ["ok", "ok"]
    assert [r["repeat"] for r in by["manifold3d"]] == [0, 1]
    # a time limit is not repeated: the next repeat would end the same way
    assert [r["status"] for r in by["tests.bad_evaluators:Hang"]] == ["tle"]
    assert [r["status"] for r in by["tests.bad_evaluators:Crash"]] == ["fail", "fail"]
    assert "SIGSEGV" in by["tests.bad_evaluators:Crash"][0]["error"]
    ok = by["manifold3d"][0]
    missing = [k for k in RUN_FIELDS if k not in ok]
    assert not missing, missing
    assert ok["n_primitives"] == 3 and ok["closed"] and ok["oriented"]
    assert ok["machine"]["n_cpus"] >= 1 and ok["case"] == "cube_sphere_sphere"
    assert ok["params"] == {"res": 8, "seed": 0}
    # a failed run still says what case it was
    assert by["tests.bad_evaluators:Hang"][0]["n_primitives"] == 3


def test_resume_skips_what_is_recorded(tmp_path):
    out = tmp_path / "r.jsonl"
    run_sweep([CASE], ["manifold3d"], _settings(out, repeat=1), progress=False)
    again = run_sweep([CASE], ["manifold3d"], _settings(out, repeat=2, resume=True), progress=False)
    assert [r["repeat"] for r in again] == [1]
    assert len(list(read_records(out))) == 2


def test_reference_and_hausdorff(tmp_path):
    pytest.importorskip("igl")
    out = tmp_path / "r.jsonl"
    recs = run_sweep([CASE], ["manifold3d"], _settings(out, repeat=1, reference=True), progress=False)
    r = recs[-1]
    assert r["reference"] in ("cgal-nef", "cgal-corefine", "libigl")
    assert r["hausdorff_rel"] < 1e-6 and r["volume_rel_diff"] < 1e-6
    assert (tmp_path / r["mesh_path"]).exists()


def test_a_killed_sweep_keeps_what_it_measured(tmp_path):
    out = tmp_path / "r.jsonl"
    cmd = [sys.executable, "-m", "csgbench.harness.cli", "run", "--case", CASE, "--evaluator",
           "manifold3d,tests.bad_evaluators:Hang", "--repeat", "1", "--timeout", "600",
           "--warmup", "0", "--no-reference", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list(read_records(out)):
            time.sleep(0.2)
        time.sleep(1.0)  # the hanging run has started
        workers = psutil.Process(proc.pid).children(recursive=True)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # the hanging evaluation dies with the sweep that launched it
    gone, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive
    recs = list(read_records(out))
    assert [(r["evaluator"], r["status"]) for r in recs] == [("manifold3d", "ok")]
    again = run_sweep([CASE], ["manifold3d", "tests.bad_evaluators:Raises"],
                      _settings(out, repeat=1, resume=True), progress=False)
    assert [r["evaluator"] for r in again] == ["tests.bad_evaluators:Raises"]


def test_cli_list_and_run(tmp_path, capsys):
    from csgbench.harness.cli import main
    assert main(["list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    names = {c["name"] for c in listing["cases"]}
    assert {"ring_spheres", "bigcylinder", "cube_sphere_sphere", "pair", "files"} <= names
    evs = {e["name"]: e for e in listing["evaluators"]}
    assert set(evs) >= {"ncsg", "manifold3d", "libigl", "libigl-nary", "cgal-nef", "cgal-corefine"}
    assert all(e["available"] or e["reason"] for e in evs.values())
    out = tmp_path / "x.jsonl"
    assert main(["run", "--case", CASE, "--evaluator", "manifold3d", "--repeat", "1",
                 "--no-reference", "--no-progress", "--out", str(out)]) == 0
    assert [r["status"] for r in read_records(out)] == ["ok"]


def test_unknown_case_is_a_clear_error(tmp_path):
    from csgbench.harness.selection import UsageError
    with pytest.raises(UsageError, match="unknown case 'nope'"):
        run_sweep(["nope"], ["manifold3d"], _settings(tmp_path / "r.jsonl"), progress=False)
    assert not (tmp_path / "r.jsonl").exists()  # refused before any work


def test_a_cases_evaluators_alternate_repeat_by_repeat_exact_baselines_first():
    tasks = sweep_tasks(["a", "b"], ["ncsg", "manifold3d", "cgal-nef"], 2)
    got = [(t.case_spec, t.repeat, t.evaluator) for t in tasks]
    assert got == [(c, r, e) for c in "ab" for r in (0, 1) for e in ("cgal-nef", "ncsg", "manifold3d")]


def test_repeat_budget_stops_further_repeats(tmp_path):
    out = tmp_path / "r.jsonl"
    recs = run_sweep([CASE], ["manifold3d"], _settings(out, repeat=3, repeat_budget_s=0.0),
                     progress=False)
    assert [r["repeat"] for r in recs] == [0]


def test_equivalent_runs_are_checked_against_p_triangle_for_triangle(tmp_path):
    """Barki Table 2: P ∩ P must be P itself; a result moved by 1e-6 is not."""
    out = tmp_path / "eq.jsonl"
    evs = ["ncsg", "tests.wrong_evaluators:ShiftIntersection"]
    run_sweep(["equivalent:model=icosphere,op=intersection"], evs,
              _settings(out, repeat=1), progress=False)
    by = {r["evaluator"]: r for r in read_records(out)}
    assert by["ncsg"]["status"] == "ok"
    assert by["ncsg"]["exact_match"] is True, by["ncsg"]["exact_match_detail"]
    wrong = by["tests.wrong_evaluators:ShiftIntersection"]
    assert wrong["status"] == "ok" and wrong["exact_match"] is False
    assert "differ" in wrong["exact_match_detail"]


def test_cases_without_a_known_result_get_no_exact_check(tmp_path):
    out = tmp_path / "r.jsonl"
    run_sweep([CASE], ["manifold3d"], _settings(out, repeat=1), progress=False)
    (r,) = read_records(out)
    assert r["exact_match"] is None and r["exact_match_detail"] is None


def test_the_reference_comes_after_the_timed_runs_fastest_first(tmp_path, capfd):
    out = tmp_path / "r.jsonl"
    recs = run_sweep([CASE], ["manifold3d"], _settings(out, repeat=1, reference=True,
                                                      reference_timeout_s=200),
                     progress=False)
    err = capfd.readouterr().err
    (r,) = recs
    # closed manifolds without complements: corefinement first, said while it runs
    assert f"computing the reference of {r['case_spec']} with cgal-corefine (limit 200 s" in err
    assert r["status"] == "ok" and r["reference"] == "cgal-corefine"
    assert r["hausdorff_rel"] is not None and r["hausdorff_rel"] < 1e-3
    # an exact evaluator's own ok run of the sweep is the reference: no extra run
    out2 = tmp_path / "r2.jsonl"
    recs = run_sweep([CASE], ["manifold3d", "cgal-corefine"],
                     _settings(out2, repeat=1, reference=True), progress=False)
    assert "computing the reference" not in capfd.readouterr().err
    by = {r["evaluator"]: r for r in recs}
    assert by["manifold3d"]["reference"] == "cgal-corefine"
    assert by["cgal-corefine"]["hausdorff"] == 0.0


def test_known_result_is_checked_only_where_it_is_the_triangles(tmp_path):
    """P ∩ P's output is compared with P triangle for triangle; for a self-intersecting P
    (cow) the solid's surface is not P's triangles, so it is left to the reference."""
    from csgbench.cases import build_case
    from csgbench.cases.models import find_model
    from csgbench.harness.runner import exact_result_check
    from csgbench.harness.treeio import save_mesh

    clean = "equivalent:model=icosphere,op=intersection,subdiv=0"
    V, F = build_case(clean).exact_result
    save_mesh(tmp_path / "clean.npz", V, F)
    assert exact_result_check(clean, str(tmp_path / "clean.npz"))["exact_match"] is True
    save_mesh(tmp_path / "less.npz", V, F[1:])
    assert exact_result_check(clean, str(tmp_path / "less.npz"))["exact_match"] is False
    if find_model("cow") is None:
        pytest.skip("model cow missing from the models folder")
    tangled = "equivalent:model=cow,op=intersection,subdiv=0"
    V, F = build_case(tangled).exact_result
    save_mesh(tmp_path / "cow.npz", V, F)
    got = exact_result_check(tangled, str(tmp_path / "cow.npz"))
    assert got["exact_match"] is None and "self-intersecting" in got["exact_match_detail"]
