"""The seeded random-tree check against an exact oracle."""
import json
from pathlib import Path

import pytest

from csgbench.harness.random_trees import random_tree, run_random_trees
from csgbench.harness.records import read_records
from csgbench.harness.tree import format_tree, primitives

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def _env(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(REPO))


def test_trees_are_deterministic_and_sized():
    for seed in range(20):
        t = random_tree(seed, use_models=False)
        assert format_tree(t) == format_tree(random_tree(seed, use_models=False))
        assert 2 <= len(primitives(t)) <= 10


def _oracle():
    from csgbench.harness.registry import describe
    for name in ("cgal-nef", "libigl-nary"):
        if describe(name).available:
            return name
    pytest.skip("no exact oracle available")


def test_an_exact_evaluator_agrees_and_a_wrong_one_is_caught(tmp_path):
    oracle = _oracle()
    out = tmp_path / "rt.jsonl"
    good = run_random_trees(3, 0, "libigl-nary" if oracle == "cgal-nef" else "cgal-nef", oracle,
                            out, tol=1e-9, use_models=False, progress=False)
    assert good == {"agree": 3}
    bad = run_random_trees(3, 0, "tests.bad_evaluators:FirstOperand", oracle, out, tol=1e-9,
                           use_models=False, progress=False)
    assert bad.get("disagree", 0) >= 2
    recs = [r for r in read_records(out) if r["evaluator"].endswith("FirstOperand")
            and r["verdict"] == "disagree"]
    d = tmp_path / "failures" / f"random-{recs[0]['seed']}-{recs[0]['evaluator']}"
    assert (d / "tree.npz").exists() and "csgbench random-trees" in (d / "command.txt").read_text()
    assert json.loads((d / "record.json").read_text())["verdict"] == "disagree"


def test_a_crashing_evaluator_is_pinned_on_its_tree(tmp_path):
    oracle = _oracle()
    out = tmp_path / "rt.jsonl"
    counts = run_random_trees(2, 5, "tests.bad_evaluators:Crash", oracle, out, use_models=False,
                              batch=2, progress=False)
    assert counts == {"error": 2}
    assert {r["seed"] for r in read_records(out)} == {5, 6}
