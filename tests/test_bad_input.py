"""Bad input through the whole harness: an invalid_input record naming the primitive and the
defect, with what the evaluator itself did; never a crash or a lost result."""
from pathlib import Path

import numpy as np
import pytest
import trimesh

from csgbench.harness.records import read_records
from csgbench.harness.runner import RunSettings, run_sweep

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def _env(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))


def _write(path, V, F):
    trimesh.Trimesh(V, F, process=False).export(path)
    return path.name


def _sweep(tmp_path, tree, evaluators):
    out = tmp_path / "r.jsonl"
    run_sweep([f"files:tree={tree}"], evaluators,
              RunSettings(out=out, repeat=1, timeout_s=120, warmup=0, reference=False),
              progress=False)
    return {r["evaluator"]: r for r in read_records(out)}


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_open_primitive_is_named_with_its_boundary_edges(workdir):
    box = trimesh.creation.box()
    a = _write(workdir / "open.obj", box.vertices, box.faces[1:])
    b = _write(workdir / "ball.obj", *(lambda m: (m.vertices * 0.7 + 0.3, m.faces))(trimesh.creation.icosphere(2)))
    recs = _sweep(workdir, f"{a} + {b}", ["manifold3d", "libigl"])
    for name, r in recs.items():
        assert r["status"] == "invalid_input", name
        assert r["error"] == "primitive 0 'open.obj': not closed, 3 boundary edges"
        assert r["input_check"] == "closed"
        # what the library itself did: its own refusal is invalid_input too
        assert r["evaluator_status"] in ("ok", "invalid_input", "fail", "unsupported"), r


def test_inside_out_primitive_is_refused_by_evaluators_without_unbounded_input(workdir):
    m = trimesh.creation.icosphere(2)
    a = _write(workdir / "inv.obj", m.vertices, m.faces[:, ::-1])
    b = _write(workdir / "b.obj", trimesh.creation.box().vertices, trimesh.creation.box().faces)
    r = _sweep(workdir, f"{a} * {b}", ["manifold3d"])["manifold3d"]
    assert r["status"] == "invalid_input" and "inside-out" in r["error"] and "'inv.obj'" in r["error"]


def test_missing_file_is_refused_before_any_work(workdir):
    from csgbench.harness.selection import UsageError
    with pytest.raises(UsageError, match="mesh file 'nothere.obj' not found"):
        _sweep(workdir, "nothere.obj + alsonot.obj", ["manifold3d"])
    assert not (workdir / "r.jsonl").exists()


def test_the_open_bunny_model_is_invalid_input():
    from csgbench.cases.models import models_dir
    if not (Path(models_dir()) / "stanford-bunny.obj").exists():
        pytest.skip(f"stanford-bunny.obj not in {models_dir()}")
    from csgbench.harness.evaluator import Capabilities
    from csgbench.harness.measure import load_job_tree, _validate
    tree, _ = load_job_tree({"case": f"files:tree='{Path(models_dir()) / 'stanford-bunny.obj'}'"})
    defect, _ = _validate(tree, Capabilities())
    assert "not closed, 223 boundary edges" in defect.message and defect.check == "closed"
