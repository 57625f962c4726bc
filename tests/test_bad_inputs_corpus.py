"""The corpus of bad and odd inputs (tests/data/bad_inputs, made by its make_corpus.py), each
run against every available evaluator: the outcome class each is expected to give, and no
crash, no traceback, no ``ok`` whose volume differs from the exact evaluators'.

``python tests/test_bad_inputs_corpus.py OUT.jsonl`` runs the sweep and prints the table.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
CORPUS = REPO / "tests" / "data" / "bad_inputs"
MANIFEST = json.loads((CORPUS / "manifest.json").read_text(encoding="utf-8"))["inputs"]
#: the evaluators the manifest has an expected outcome for (make_corpus.EVALUATORS)
EXPECTED_FOR = set(MANIFEST[0]["expected"]) if MANIFEST else set()
EXACT = ("ncsg", "cgal-nef", "cgal-corefine", "libigl")
VOLUME_RTOL = 1e-6


def outcome_class(rec: dict) -> str:
    """error / ok / unsupported / tle / fail (the evaluator's own one-line reason, no
    traceback), or what went wrong (a crash, a traceback, ...)."""
    st = rec.get("status")
    if st == "invalid_input":
        return "error"
    if st in ("ok", "unsupported", "tle"):
        return st
    if st == "fail" and rec.get("error") and "\n" not in rec["error"] \
            and not rec.get("traceback"):
        return "fail"
    return f"{st}: {str(rec.get('error'))[:80]}"


RUN_TIMEOUT_S = 180   # libigl takes ~50 s on the 500-leaf trees on a loaded 2-core machine


def run_corpus(out: Path, workdir: Path, evaluators: list[str], jobs: int = 2) -> dict:
    """Every input with every evaluator, in ``workdir`` (a copy of the corpus)."""
    import os
    from csgbench.harness.runner import RunSettings, run_sweep
    if workdir.exists():
        shutil.rmtree(workdir)
    shutil.copytree(CORPUS, workdir)
    old = os.getcwd()
    os.chdir(workdir)
    try:
        specs = [f"files:tree={i['tree']}" for i in MANIFEST]
        run_sweep(specs, evaluators, RunSettings(out=out, repeat=1, timeout_s=RUN_TIMEOUT_S,
                                                 warmup=0, reference=False, jobs=jobs,
                                                 keep_meshes="none", resume=True),
                  progress=False)
    finally:
        os.chdir(old)
    from csgbench.harness.records import read_records
    by = {}
    for r in read_records(out):
        by[(r["case_spec"], r["evaluator"])] = r
    return {(i["name"], e): by.get((f"files:tree={i['tree']}", e))
            for i in MANIFEST for e in evaluators}


def reference_volume(item: dict, recs: dict, evaluators: list[str]) -> float | None:
    """The analytic volume, else the volume of the first exact evaluator that gave ok."""
    if item["volume"] is not None:
        return item["volume"]
    for e in EXACT:
        r = recs.get((item["name"], e))
        if e in evaluators and r and r.get("status") == "ok":
            return r["volume"]
    return None


def _leaf_files(item: dict) -> list[str]:
    from csgbench.harness.tree import parse_tree, primitives
    return [p.name for p in primitives(parse_tree(item["tree"]))]


def table(recs: dict, evaluators: list[str]) -> str:
    w = max(len(i["name"]) for i in MANIFEST)
    lines = [" " * w + "  " + "  ".join(f"{e:<13}" for e in evaluators)]
    for i in MANIFEST:
        cells = []
        for e in evaluators:
            r = recs.get((i["name"], e))
            cells.append(f"{outcome_class(r) if r else 'missing':<13.13}")
        lines.append(f"{i['name']:<{w}}  " + "  ".join(cells))
    return "\n".join(lines)


def _available() -> list[str]:
    from csgbench.harness.isolation import run_isolated
    out = run_isolated("csgbench.harness.registry:describe_all", {}, timeout_s=300)
    assert out.status == "ok", out.error
    return [e["name"] for e in out.result if e["available"]]


@pytest.fixture(scope="module")
def corpus_runs(tmp_path_factory):
    import os
    os.environ["PYTHONPATH"] = str(REPO)
    # The expectations are written by hand for the evaluators make_corpus.py names; one
    # without them (a newer baseline) is left out here and named by the test below.
    evaluators = [e for e in _available() if e in EXPECTED_FOR]
    tmp = tmp_path_factory.mktemp("corpus")
    recs = run_corpus(tmp / "corpus.jsonl", tmp / "in", evaluators)
    print("\n" + table(recs, evaluators))
    return recs, evaluators


def test_the_corpus_is_made_by_its_script(tmp_path):
    shutil.copytree(CORPUS, tmp_path / "c")
    subprocess.run([sys.executable, str(tmp_path / "c" / "make_corpus.py")], check=True,
                   capture_output=True)
    for p in [*CORPUS.iterdir(), *(CORPUS / "many").iterdir()]:
        if p.is_file():
            rel = p.relative_to(CORPUS)
            assert (tmp_path / "c" / rel).read_bytes() == p.read_bytes(), rel
    assert len(MANIFEST) >= 30


def test_evaluators_without_written_expectations_are_named():
    missing = [e for e in _available() if e not in EXPECTED_FOR]
    if missing:
        pytest.skip("no expected outcomes written in make_corpus.py yet for: "
                    + ", ".join(missing))


@pytest.mark.slow
@pytest.mark.parametrize("item", MANIFEST, ids=[i["name"] for i in MANIFEST])
def test_each_input_gives_its_expected_outcome(corpus_runs, item):
    recs, evaluators = corpus_runs
    if item["name"] == "self_intersecting" and "ncsg" not in evaluators:
        pytest.skip("the exact self-intersection test is ncsg's")
    ref = reference_volume(item, recs, evaluators)
    for e in evaluators:
        r = recs[(item["name"], e)]
        assert r is not None, f"{e}: no record"
        got = outcome_class(r)
        want = item["expected"][e]
        wants = want if isinstance(want, list) else [want]
        if wants == ["wrong"]:
            # a float library's known wrong answer: still ok, closed; the volume must be seen
            # to differ, so that a fixed library (or a broken reference) is noticed
            assert got == "ok", (e, got, r.get("error"))
            assert ref is not None and r["volume"] != pytest.approx(ref, rel=VOLUME_RTOL), \
                (e, r["volume"], ref)
            continue
        assert got in wants, (e, got, r.get("error"))
        assert not r.get("traceback"), (e, r["traceback"])
        if got == "error":
            # names the primitive (the file) and the defect, in one line
            msg = r["error"]
            assert "\n" not in msg, (e, msg)
            if r["input_check"] != "evaluator":
                # the harness's own check words the defect; an evaluator's own refusal (input
                # it declared it takes) is in its words, and must still name the file
                assert item["defect"] in msg, (e, msg)
            assert any(repr(f) in msg for f in _leaf_files(item)), (e, msg)
            assert r["input_check"], (e, r)
        if got == "ok":
            assert ref is not None, f"{e}: no reference volume for {item['name']}"
            assert r["volume"] == pytest.approx(ref, rel=VOLUME_RTOL), \
                f"{e}: ok but wrong: volume {r['volume']} where the solid's is {ref}"
            assert r["closed"] and r["oriented"], (e, r)


if __name__ == "__main__":
    import tempfile
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "corpus.jsonl"
    evs = sys.argv[2].split(",") if len(sys.argv) > 2 else _available()
    recs = run_corpus(out.resolve(), out.resolve().parent / "corpus_in", evs)
    print(table(recs, evs))
    for i in MANIFEST:
        ref = reference_volume(i, recs, evs)
        for e in evs:
            r = recs[(i["name"], e)]
            want = i["expected"][e]
            if want == "wrong":
                continue
            if r and outcome_class(r) not in (want if isinstance(want, list) else [want]):
                print(f"UNEXPECTED {i['name']} {e}: {outcome_class(r)} (expected "
                      f"{i['expected'][e]}): {str(r.get('error'))[:200]}")
            elif r and r["status"] == "ok" and ref and abs(r["volume"] - ref) > VOLUME_RTOL * abs(ref):
                print(f"WRONG {i['name']} {e}: volume {r['volume']} vs {ref}")
