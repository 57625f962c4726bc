"""Each run in its own process: hangs, crashes and memory hogs are contained and reported."""
import os
from pathlib import Path

import numpy as np
import pytest

from csgbench.harness.isolation import run_isolated
from csgbench.harness.tree import Primitive, Union
from csgbench.harness.treeio import save_tree

REPO = Path(__file__).resolve().parent.parent

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


@pytest.fixture
def tree_file(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))  # the worker must find tests.bad_evaluators
    p = tmp_path / "tree.npz"
    save_tree(p, Union(Primitive("a", CUBE_V, CUBE_F), Primitive("b", CUBE_V + 0.5, CUBE_F)))
    return str(p)


def _run(tree_file, evaluator, **kw):
    return run_isolated("csgbench.harness.measure:evaluate_job",
                        {"job": {"tree_file": tree_file}, "evaluator": evaluator, "warmup": 0},
                        **kw)


def test_hanging_evaluator_is_a_time_limit(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Hang", timeout_s=3)
    assert out.status == "tle" and "3 s" in out.error
    assert out.elapsed_s < 15


def test_crashing_evaluator_is_a_failure_with_the_signal(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Crash", timeout_s=60)
    assert out.status == "fail" and "SIGSEGV" in out.error


def test_exiting_evaluator_is_a_failure_with_the_code(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Exits", timeout_s=60)
    assert out.status == "fail" and "code 3" in out.error


def test_memory_hog_is_stopped_at_the_cap(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Hog", timeout_s=120, mem_limit_mb=600)
    assert out.status == "mle", out.error


def test_an_exception_is_a_fail_record_with_the_message(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Raises", timeout_s=60)
    assert out.status == "ok"  # the worker itself finished and reported
    assert out.result["status"] == "fail" and "library says no" in out.result["error"]


def test_a_good_run_reports_times_memory_and_checks(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:FirstOperand", timeout_s=60)
    r = out.result
    assert r["status"] == "ok"
    assert r["wall_s"] >= 0 and r["convert_s"] >= 0 and r["peak_mem_mb"] >= 0
    assert r["tris_out"] == 12 and r["closed"] and r["oriented"]
    assert r["volume"] == pytest.approx(1.0)
    assert r["n_primitives"] == 2 and r["faces_total"] == 24


def test_invalid_input_is_recorded_with_what_the_evaluator_did(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    p = tmp_path / "open.npz"
    save_tree(p, Union(Primitive("a", CUBE_V, CUBE_F[1:]), Primitive("b", CUBE_V + 0.5, CUBE_F)))
    out = _run(str(p), "tests.bad_evaluators:FirstOperand", timeout_s=60)
    r = out.result
    assert r["status"] == "invalid_input"
    assert r["error"] == "primitive 0 'a': not closed, 3 boundary edges"
    assert r["evaluator_status"] == "ok"


def test_unknown_evaluator_is_unavailable(tree_file):
    out = _run(tree_file, "tests.bad_evaluators:Missing", timeout_s=60)
    assert out.result["status"] == "unavailable"


def test_cpu_affinity_is_applied(tree_file):
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs two CPUs")
    out = _run(tree_file, "tests.bad_evaluators:FirstOperand", timeout_s=60, cpus=[0])
    assert out.result["cpus"] == [0]
