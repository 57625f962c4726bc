"""Tests of the Boolean-identity sweeps (csgbench.harness.identities): laws, operand families, verdicts,
records, resume, failure folders and summaries.

The sweeps run real workers on small operands (the primitives family, one or two seeds);
evaluators that cannot be imported here are skipped.
"""
from __future__ import annotations

import csv
import json
import shlex
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from csgbench.harness.cli import main as cli_main
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.identities.laws import CONSTANTS, E3, EMPTY, LAWS, select_laws
from csgbench.cases.operands import FAMILIES, NAMES, generate, nonmanifold_vertex_count
from csgbench.harness.identities.summary import pass_rate_matrix, topology_table, verdict_counts
from csgbench.harness.identities.sweep import IdentitySettings, run_identities
from csgbench.harness.identities.verdict import SideOutcome, constant_side, judge
from csgbench.harness.metrics import compare_files
from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.records import read_records
from csgbench.harness.tree import format_tree, parse_tree

REPO = Path(__file__).resolve().parent.parent
WRONG = "tests.wrong_evaluators:"


@pytest.fixture(autouse=True)
def _workers_import_tests(monkeypatch):
    # Workers import evaluators named by path (tests.wrong_evaluators:...) from the repo.
    monkeypatch.setenv("PYTHONPATH", str(REPO))


def _available(name: str) -> bool:
    from csgbench.harness.isolation import run_isolated
    out = run_isolated("csgbench.harness.identities.sweep:describe_evaluators", {"names": [name]},
                       timeout_s=120)
    return out.status == "ok" and out.result[name]["available"]


def _sweep(tmp_path: Path, name: str = "id", **kw) -> tuple[list[dict], Path]:
    out = tmp_path / f"{name}.jsonl"
    kw.setdefault("families", ["primitives"])
    kw.setdefault("jobs", 2)
    kw.setdefault("timeout_s", 120.0)
    new = run_identities(IdentitySettings(out=out, **kw), progress=False)
    return new, out


def _by(recs, **match):
    return [r for r in recs if all(r.get(k) == v for k, v in match.items())]


# ---------------------------------------------------------------- laws
def test_the_16_laws_of_table_3():
    path = REPO / "harness" / "report" / "published" / "barki2015_table3_identities.csv"
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["law"] for r in rows] == list(LAWS)
    for r in rows:
        assert LAWS[r["law"]].identity == r["identity"]
    assert select_laws("all") == list(LAWS)
    assert select_laws("de_morgan") == ["de_morgan_union", "de_morgan_intersection"]
    with pytest.raises(KeyError):
        select_laws("no_such_law")


def test_law_sides_are_trees_over_the_operands():
    from csgbench.harness.tree import Primitive
    nodes = {n: Primitive(n) for n in NAMES}
    for law in LAWS.values():
        for w in ("lhs", "rhs"):
            t = law.side(w, nodes)
            if isinstance(t, str):
                assert t in (E3, EMPTY)
                continue
            text = format_tree(t)
            assert format_tree(parse_tree(text)) == text
    assert LAWS["complement_union"].rhs == E3 and LAWS["complement_intersection"].rhs == EMPTY
    assert format_tree(LAWS["associative_union"].side("lhs", nodes)) == "P + (Q + R)"
    assert format_tree(LAWS["de_morgan_union"].side("rhs", nodes)) == "~P * ~Q"


# ---------------------------------------------------------------- operand families
@pytest.mark.parametrize("family", [f for f in FAMILIES if f not in ("cumulative",)])
def test_families_are_seeded_and_saved(family, tmp_path):
    a, b = generate(family, 3), generate(family, 3)
    if a.skipped:
        pytest.skip(a.skipped)
    assert set(a.operands) == set(NAMES)
    for n in NAMES:
        assert np.array_equal(a.operands[n].V, b.operands[n].V)
        assert np.array_equal(a.operands[n].F, b.operands[n].F)
    a.save(tmp_path / "ops.npz")
    c = type(a).load(tmp_path / "ops.npz")
    assert c.describe() == a.describe()
    assert generate(family, 4).describe() != a.describe() or family == "equivalent"


def test_families_have_their_topology():
    seeds = range(1, 6)
    reps = {f: [generate(f, s) for s in seeds] for f in
            ("non_manifold", "combinatorially_open", "degenerate_facets", "unbounded",
             "inside_out", "equivalent", "complementary", "intra_mesh_disjoint")}
    assert any(op.describe()["nonmanifold_edges"] or op.describe()["nonmanifold_vertices"]
               for s in reps["non_manifold"] for op in s.operands.values())
    for s in reps["combinatorially_open"]:       # T-junctions: open, yet the same volume
        for op in s.operands.values():
            rep = inspect_mesh(op.V, op.F)
            assert rep.boundary_edges > 0 and op.params["inserted_vertices"] > 0
    for s in reps["degenerate_facets"]:
        for op in s.operands.values():
            a, b, c = (op.V[op.F[:, k]] for k in range(3))
            area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
            assert (area == 0).sum() == op.params["zero_area_faces"] > 0
            assert inspect_mesh(op.V, op.F).closed
    for s in reps["unbounded"]:
        assert any(op.flip == "node" for op in s.operands.values())
    for s in reps["inside_out"]:
        assert any(op.flip == "mesh" and inspect_mesh(op.V, op.F).volume < 0
                   for op in s.operands.values())
    for s in reps["equivalent"] + reps["complementary"]:   # P's triangles in another order
        P, Q = s.operands["P"], s.operands["Q"]
        assert same_triangles(P.V, P.F, Q.V, Q.F)[0] and not np.array_equal(P.F, Q.F)
    for s in reps["complementary"]:
        assert s.operands["Q"].flip == "node"
    for s in reps["intra_mesh_disjoint"]:
        assert s.operands["P"].params["n"] >= 2 and s.operands["Q"].kind == "hollow_sphere"
    assert FAMILIES["non_manifold"].topology == "non_manifoldness"


def test_coplanar_family_has_exactly_coplanar_faces():
    for seed in range(1, 11):
        ops = generate("coplanar", seed).operands
        P, Q = ops["P"], ops["Q"]
        # an exactly shared face plane: a coordinate value that is a face of both boxes
        planes = lambda o: {(k, v) for k in range(3)  # noqa: E731
                            for v in (o.V[:, k].min(), o.V[:, k].max())}
        assert planes(P) & planes(Q), seed
        for op in ops.values():
            rep = inspect_mesh(op.V, op.F)
            assert rep.closed and rep.oriented and rep.volume > 0


def test_rotated_coplanar_family_has_nearly_not_exactly_coplanar_faces():
    from fractions import Fraction

    def planes(op):
        # exact plane (n, d) with n.x = d of every triangle, n scaled to a unit first entry
        out = set()
        for f in op.F:
            a, b, c = ([Fraction(float(x)) for x in op.V[i]] for i in f)
            u = [b[k] - a[k] for k in range(3)]
            v = [c[k] - a[k] for k in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            out.add(tuple(n + [sum(n[k] * a[k] for k in range(3))]))
        return out

    def normalised(p):
        m = max(abs(x) for x in p[:3])
        return tuple(x / m for x in p)

    near = 0
    for seed in range(1, 6):
        ops = generate("rotated_coplanar", seed).operands
        P, Q = ops["P"], ops["Q"]
        for op in ops.values():
            rep = inspect_mesh(op.V, op.F)
            assert rep.closed and rep.oriented and rep.volume > 0
        pp = {normalised(p) for p in planes(P)}
        pq = {normalised(p) for p in planes(Q)}
        # rotated, the boxes' shared planes are no longer exactly shared...
        assert not pp & pq, seed
        # ...but within rounding of each other
        close = [(a, b) for a in pp for b in pq
                 if max(abs(float(x - y)) for x, y in zip(a, b)) < 1e-12]
        near += bool(close)
    assert near >= 4


def test_count_deals_cases_round_robin_over_the_families():
    from csgbench.harness.identities.sweep import plan_cases
    from csgbench.cases.operands import select_families
    fams = select_families(["coplanar", "primitives", "non_manifold"])  # canonical order
    assert sorted(fams) == ["coplanar", "non_manifold", "primitives"]
    cases = plan_cases(IdentitySettings(out=Path("x.jsonl"), families=fams, seed=5, count=7))
    a, b, c = fams
    assert cases == [(a, 5), (b, 5), (c, 5), (a, 6), (b, 6), (c, 6), (a, 7)]
    # one case of a larger sweep is exactly --family F --seed S --count 1
    one = plan_cases(IdentitySettings(out=Path("x.jsonl"), families=["coplanar"], seed=6,
                                      count=1))
    assert one == [("coplanar", 6)]


def test_nonmanifold_vertex_count():
    from csgbench.cases import shapes
    from csgbench.cases.cube_grid import occupancy, voxel_boundary
    assert nonmanifold_vertex_count(shapes.uv_sphere()[1]) == 0
    assert nonmanifold_vertex_count(voxel_boundary(occupancy(2, 2, 2, "vertex"))[1]) == 1


def test_missing_models_are_skipped_with_the_reason(tmp_path, monkeypatch):
    monkeypatch.setenv("CSGBENCH_MODELS", str(tmp_path / "nowhere"))
    s = generate("models", 1)
    assert s.skipped and "model" in s.skipped


# ---------------------------------------------------------------- verdicts, no workers
def _ok(tris=10, unbounded=False, closed=True, oriented=True, volume=1.0, mesh="m"):
    return SideOutcome("ok", tris=tris, closed=closed, oriented=oriented,
                       unbounded=unbounded, volume=volume, mesh=mesh)


def _same(a, b):
    return {"hausdorff": 0.0, "hausdorff_rel": 0.0, "volume_rel_diff": 0.0,
            "volume": 1.0, "volume_ref": 1.0, "bbox_diagonal": 1.0}


def test_judge_tells_empty_from_all_of_space():
    empty_bounded = _ok(tris=0, volume=0.0)
    empty_unbounded = _ok(tris=0, unbounded=True, volume=0.0)
    assert judge(empty_unbounded, constant_side(E3), 1e-9)["verdict"] == "pass"
    assert judge(empty_bounded, constant_side(EMPTY), 1e-9)["verdict"] == "pass"
    v = judge(empty_bounded, constant_side(E3), 1e-9)
    assert v["verdict"] == "fail" and v["checks_failed"] == ["unbounded"]
    assert CONSTANTS[EMPTY] in v["reason"] and CONSTANTS[E3] in v["reason"]
    v = judge(_ok(), constant_side(EMPTY), 1e-9)
    assert v["verdict"] == "fail" and v["checks_failed"] == ["emptiness"]


def test_judge_checks_and_precedence():
    assert judge(_ok(), _ok(), 1e-9, _same)["verdict"] == "pass"
    v = judge(_ok(closed=False), _ok(), 1e-9, _same)
    assert v["verdict"] == "fail" and v["checks_failed"] == ["closed"]
    v = judge(_ok(), _ok(unbounded=True), 1e-9, _same)
    assert v["checks_failed"] == ["unbounded"]
    far = lambda a, b: dict(_same(a, b), hausdorff=0.1, hausdorff_rel=0.1,  # noqa: E731
                            volume_rel_diff=2e-9)
    v = judge(_ok(), _ok(), 1e-9, far)
    assert v["checks_failed"] == ["hausdorff", "volume"] and "0.1" in v["reason"]
    uns = SideOutcome("unsupported", "no complement")
    crash = SideOutcome("crash", "worker crashed with SIGSEGV")
    assert judge(uns, _ok(), 1e-9, _same)["verdict"] == "unsupported"
    assert judge(SideOutcome("rejected", "x"), _ok(), 1e-9, _same)["verdict"] == "unsupported"
    assert judge(uns, crash, 1e-9, _same)["verdict"] == "error"
    v = judge(_ok(), SideOutcome("tle", "time limit"), 1e-9, _same)
    assert v["verdict"] == "error" and v["reason"].startswith("rhs: tle")

    def broken(a, b):
        raise RuntimeError("fail: worker crashed")
    assert judge(_ok(), _ok(), 1e-9, broken)["verdict"] == "error"


def test_compare_files(tmp_path):
    from csgbench.cases import shapes
    from csgbench.harness.treeio import save_mesh
    V, F = shapes.uv_sphere((0, 0, 0), 1.0, 12, 8)
    save_mesh(tmp_path / "a.npz", V, F)
    save_mesh(tmp_path / "c.npz", V + [1e-6, 0, 0], F)
    d = compare_files(str(tmp_path / "a.npz"), str(tmp_path / "a.npz"))
    assert d["identical"] and d["hausdorff"] == 0 and d["hausdorff_rel"] == 0
    d = compare_files(str(tmp_path / "a.npz"), str(tmp_path / "c.npz"), samples=500)
    assert 1e-7 < d["hausdorff_rel"] < 1e-5 and d["volume_rel_diff"] < 1e-12
    assert not d["identical"]


def test_volume_difference_counts_only_beyond_the_rounding_of_the_vertices():
    from csgbench.harness.metrics import compare
    from tests.test_ncsg_general import box
    # a sliver 1e-16 thick (two exact evaluators' rounded outputs between nearly coplanar
    # faces): its volume is all rounding, so the two volumes may differ by most of it
    V, F = box((0.0, 0.0, 0.0), (1.0, 1.0, 1e-16))
    W, _ = box((0.0, 0.0, 0.0), (1.0, 1.0, 3e-16))
    d = compare((V, F, False), (W, F, False), samples=200)
    assert d["volume_rel_diff"] == 0 and d["volume_rounding"] > 2e-16
    # a real difference is not explained by rounding: the same boxes 1e-3 thick vs 3e-3
    V, F = box((0.0, 0.0, 0.0), (1.0, 1.0, 1e-3))
    W, _ = box((0.0, 0.0, 0.0), (1.0, 1.0, 3e-3))
    d = compare((V, F, False), (W, F, False), samples=200)
    assert abs(d["volume_rel_diff"] - 2 / 3) < 1e-9


# ---------------------------------------------------------------- summaries, synthetic
def _records(rows):
    return pd.DataFrame([dict(kind="identity", law=l, family=f, evaluator=e, verdict=v,
                              topology=FAMILIES[f].topology) for l, f, e, v in rows])


def test_pass_rate_never_counts_unsupported():
    df = _records([("idempotent_union", "primitives", "a", "pass"),
                   ("idempotent_union", "primitives", "a", "fail"),
                   ("idempotent_union", "primitives", "a", "unsupported"),
                   ("complement_union", "primitives", "a", "unsupported"),
                   ("complement_union", "primitives", "b", "error"),
                   ("idempotent_union", "primitives", "b", "pass")])
    m = pass_rate_matrix(df, "law")
    assert list(m.index) == ["idempotent_union", "complement_union"]
    assert m.loc["idempotent_union", "a"] == 0.5
    assert np.isnan(m.loc["complement_union", "a"])
    assert m.loc["complement_union", "b"] == 0.0
    s = pass_rate_matrix(df, "law", counts=True)
    assert s.loc["idempotent_union", "a"] == "0.50 (1/2) u1"
    assert s.loc["complement_union", "a"] == "- u1"
    c = verdict_counts(df, "family")
    assert int(c.loc[c.evaluator == "a", "unsupported"].iloc[0]) == 2


def test_topology_table_layout():
    df = _records([("commutative_union", "non_manifold", "x", "pass"),
                   ("commutative_union", "non_manifold", "y", "unsupported"),
                   ("commutative_union", "non_manifold", "z", "pass"),
                   ("commutative_union", "non_manifold", "z", "fail"),
                   ("commutative_union", "unbounded", "y", "pass"),
                   ("commutative_union", "primitives", "x", "fail")])
    t = topology_table(df)
    assert list(t.index)[:2] == ["non_manifoldness", "unboundedness"] and len(t) == 8
    assert t.loc["non_manifoldness", "x"] == "YES"
    assert t.loc["non_manifoldness", "y"] == "NO2"
    assert t.loc["non_manifoldness", "z"] == "NO1"
    assert t.loc["unboundedness", "y"] == "YES" and t.loc["unboundedness", "x"] == ""
    # a law unbounded on any operands (P + ~P) says nothing of the topology...
    more = _records([("complement_union", "equivalent", "y", "unsupported"),
                     ("commutative_union", "equivalent", "y", "pass")])
    assert topology_table(more).loc["equivalence", "y"] == "YES"
    # ...unless the operands themselves were refused
    more["unsupported_kind"] = ["operands", None]
    assert topology_table(more).loc["equivalence", "y"] == "NO2"


# ---------------------------------------------------------------- sweeps with workers
CORRECT = [("libigl-nary", 2), ("cgal-nef", 1), ("ncsg", 1)]


@pytest.mark.slow
@pytest.mark.parametrize("evaluator,count", CORRECT, ids=[c[0] for c in CORRECT])
def test_a_correct_evaluator_passes_every_law(evaluator, count, tmp_path):
    if not _available(evaluator):
        pytest.skip(f"{evaluator} unavailable")
    new, out = _sweep(tmp_path, evaluators=[evaluator], count=count)
    assert len(new) == 16 * count
    bad = [(r["law"], r["seed"], r["verdict"], r["reason"]) for r in new if r["verdict"] != "pass"]
    assert not bad
    for r in new:
        assert r["hausdorff_rel"] <= 1e-9 and r["volume_rel_diff"] <= 1e-9
        for k in ("law", "family", "seed", "operands", "evaluator", "verdict", "reason",
                  "lhs_status", "rhs_status", "hausdorff_rel", "volume_rel_diff", "lhs_s",
                  "rhs_s", "machine", "libs", "git_commit", "timestamp"):
            assert k in r, k
        assert r["kind"] == "identity"
        assert [o["name"] for o in r["operands"]] == list(LAWS[r["law"]].operands)
    assert not (tmp_path / "failures").exists()


EXPECT = [  # (wrong evaluator, law, checks that must trip, checks that must not)
    ("DropFace", "idempotent_union", {"closed"}, set()),
    ("SwapNestedUnion", "associative_union", {"hausdorff", "volume"}, set()),
    ("IgnoreComplement", "complement_union", {"unbounded", "emptiness"}, set()),
    ("LoseUnboundedFlag", "complement_union", {"unbounded"}, {"emptiness", "hausdorff"}),
    ("DoubleUnion", "idempotent_union", {"volume"}, {"hausdorff", "closed"}),
    ("ShiftIntersection", "idempotent_intersection", {"hausdorff"}, {"volume", "closed"}),
]


@pytest.mark.slow
def test_wrong_evaluators_fail_the_checks_they_should(tmp_path):
    if not _available("libigl-nary"):
        pytest.skip("libigl-nary unavailable")
    evs = [WRONG + e for e, *_ in EXPECT] + ["tests.bad_evaluators:Crash"]
    laws = sorted({law for _, law, *_ in EXPECT})
    new, out = _sweep(tmp_path, evaluators=evs, laws=laws)
    assert len(new) == len(evs) * len(laws)
    for e, law, trip, clean in EXPECT:
        (r,) = _by(new, evaluator=WRONG + e, law=law)
        assert r["verdict"] == "fail", (e, r["reason"])
        assert trip <= set(r["checks_failed"]), (e, r["checks_failed"])
        assert not clean & set(r["checks_failed"]), (e, r["checks_failed"])
        folder = Path(r["failure_dir"])
        assert (folder / "README.txt").exists() and (folder / "record.json").exists()
    # a crashing evaluator gives errors, and the sweep went on to every other verdict
    for r in _by(new, evaluator="tests.bad_evaluators:Crash"):
        assert r["verdict"] == "error" and "SIGSEGV" in r["reason"]
    assert len(list(read_records(out))) == len(new)


@pytest.mark.slow
def test_batched_and_unbatched_sweeps_give_the_same_verdicts(tmp_path):
    if not _available("libigl-nary"):
        pytest.skip("libigl-nary unavailable")
    kw = dict(evaluators=["ncsg", "libigl-nary"], families=["primitives", "unbounded"],
              count=2, laws=["idempotent_union", "complement_union", "de_morgan_union",
                             "absorption_intersection"])
    a, _ = _sweep(tmp_path, "batched", **kw)
    b, _ = _sweep(tmp_path, "unbatched", batch=False, **kw)
    key = lambda r: (r["law"], r["family"], r["seed"], r["evaluator"])  # noqa: E731
    assert len(a) == len(b) == 2 * 2 * 4
    assert {key(r): r["verdict"] for r in a} == {key(r): r["verdict"] for r in b}
    assert all(r.get("batch") == 4 for r in a) and not any("batch" in r for r in b)
    for ra in a:
        (rb,) = [r for r in b if key(r) == key(ra)]
        assert ra["lhs_tris"] == rb["lhs_tris"] and ra["rhs_tris"] == rb["rhs_tris"]


@pytest.mark.slow
def test_a_hanging_batch_is_judged_again_verdict_by_verdict(tmp_path):
    new, out = _sweep(tmp_path, evaluators=["tests.bad_evaluators:Hang"],
                      laws=["idempotent_union", "commutative_union"], timeout_s=3.0)
    assert len(new) == 2
    for r in new:
        assert r["verdict"] == "error" and "time limit" in r["reason"], r["reason"]
        assert "batch" not in r
    assert len(list(read_records(out))) == 2


@pytest.mark.slow
def test_unsupported_is_never_a_pass(tmp_path):
    if not _available("manifold3d"):
        pytest.skip("manifold3d unavailable")
    new, out = _sweep(tmp_path, evaluators=["manifold3d"],
                      laws=["complement_union", "de_morgan_union", "complement_intersection"])
    v = {r["law"]: r for r in new}
    assert v["complement_union"]["verdict"] == "unsupported"
    assert v["de_morgan_union"]["verdict"] == "unsupported"
    assert "unbounded" in v["complement_union"]["reason"]
    # P * ~P is rewritten to P - P: bounded, and manifold3d gets it right (empty)
    assert v["complement_intersection"]["verdict"] == "pass"
    df = pd.DataFrame(new)
    m = pass_rate_matrix(df, "law")
    assert np.isnan(m.loc["complement_union", "manifold3d"])
    assert pass_rate_matrix(df, "family").loc["primitives", "manifold3d"] == 1.0
    assert not (tmp_path / "failures").exists()


@pytest.mark.slow
def test_inside_out_operands_for_an_evaluator_that_takes_them(tmp_path):
    if not _available("ncsg"):
        pytest.skip("ncsg unavailable")
    new, _ = _sweep(tmp_path, evaluators=["ncsg"], families=["inside_out"],
                    laws=["commutative_union", "complement_intersection", "de_morgan_union"])
    assert [r["verdict"] for r in new] == ["pass"] * 3, [r["reason"] for r in new]
    assert any(o["flip"] == "mesh" for r in new for o in r["operands"])


def test_inside_out_family_needs_the_capability(tmp_path):
    new, _ = _sweep(tmp_path, evaluators=["manifold3d"], families=["inside_out"],
                    laws=["commutative_union"])
    (r,) = new
    assert r["verdict"] == "unsupported" and "unbounded_input" in r["reason"]


@pytest.mark.slow
def test_failure_folder_reproduces_the_verdict(tmp_path):
    if not _available("libigl-nary"):
        pytest.skip("libigl-nary unavailable")
    ev = WRONG + "DropFace"
    new, out = _sweep(tmp_path, evaluators=[ev], laws=["commutative_intersection"], seed=5)
    (r,) = new
    assert r["verdict"] == "fail"
    folder = Path(r["failure_dir"])
    name = f"commutative_intersection.primitives.s5.{ev.replace(':', '_')}"
    assert folder == tmp_path / "failures" / name
    for f in ("P.obj", "Q.obj", "lhs_tree.npz", "rhs_tree.npz", "lhs_tree.txt", "lhs_result.obj",
              "rhs_result.obj", "lhs_result.npz", "README.txt", "command.txt", "record.json"):
        assert (folder / f).exists(), f
    import trimesh
    m = trimesh.load(folder / "P.obj", process=False, force="mesh")
    assert len(m.faces) == r["operands"][0]["faces"]
    assert (folder / "lhs_tree.txt").read_text().strip() == r["lhs_tree"] == "P * Q"
    from csgbench.harness.treeio import load_tree
    assert format_tree(load_tree(folder / "lhs_tree.npz")) == "P * Q"
    command = (folder / "command.txt").read_text().strip()
    assert command in (folder / "README.txt").read_text()
    argv = shlex.split(command)
    assert argv[:2] == ["csgbench", "identities"] and "--count" in argv
    assert cli_main(argv[1:]) == 0
    (again,) = [x for x in read_records(folder / "repro" / "identities.jsonl")]
    assert (again["verdict"], again["checks_failed"]) == (r["verdict"], r["checks_failed"])
    assert again["operands"] == r["operands"]


@pytest.mark.slow
def test_resume_adds_no_duplicates(tmp_path, capsys):
    if not _available("manifold3d"):
        pytest.skip("manifold3d unavailable")
    argv = ["identities", "--count", "1", "--seed", "2", "--laws",
            "idempotent_union,commutative_union,complement_union", "--family", "primitives",
            "--evaluator", "manifold3d", "--out", str(tmp_path / "r.jsonl"), "--no-progress"]
    assert cli_main(argv) == 0
    first = list(read_records(tmp_path / "r.jsonl"))
    assert len(first) == 3
    assert cli_main(argv + ["--resume"]) == 0
    again = list(read_records(tmp_path / "r.jsonl"))
    assert len(again) == 3
    assert cli_main(argv[:2] + ["2"] + argv[3:] + ["--resume"]) == 0   # one more seed
    third = list(read_records(tmp_path / "r.jsonl"))
    keys = [(r["law"], r["seed"], r["evaluator"]) for r in third]
    assert len(keys) == 6 and len(set(keys)) == 6
    text = capsys.readouterr().out
    assert "Pass rate, law x evaluator" in text and "Topology" in text
    for f in ("r.pass_rate_law.csv", "r.pass_rate_family.csv", "r.topology.csv", "r.summary.md"):
        assert (tmp_path / f).exists()
    assert not (tmp_path / "r.work").exists()


def test_cli_lists_laws_and_families(capsys):
    assert cli_main(["identities", "--list"]) == 0
    text = capsys.readouterr().out
    for name in list(LAWS) + list(FAMILIES):
        assert name in text


@pytest.mark.slow
def test_resume_reuses_cached_sides_only_from_the_same_code(tmp_path):
    if not _available("manifold3d"):
        pytest.skip("manifold3d unavailable")
    argv = ["identities", "--count", "1", "--seed", "2", "--laws", "idempotent_union",
            "--family", "primitives", "--evaluator", "manifold3d", "--keep-work",
            "--out", str(tmp_path / "r.jsonl"), "--no-progress"]
    assert cli_main(argv) == 0
    work = tmp_path / "r.work"
    marker = work / "sides" / "marker"
    marker.write_text("a side cached by this code")
    assert cli_main(argv + ["--resume"]) == 0
    assert marker.exists()                      # same code: the cache is kept
    stamp = json.loads((work / "code.json").read_text())
    (work / "code.json").write_text(json.dumps(dict(stamp, git_commit="0" * 40)))
    assert cli_main(argv + ["--resume"]) == 0
    assert not marker.exists()                  # other code: its sides are not reused
    assert json.loads((work / "code.json").read_text()) == stamp
