"""OpenSCAD's tessellation of sphere/cylinder (the documented rule, and OpenSCAD's own output
when the program is installed), and the ``scad:``/``csg:`` case kinds end to end."""
from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from csgbench.cases.openscad import tessellate
from csgbench.cases.openscad.meshes import read_off
from csgbench.cases.openscad.render import run_openscad
from csgbench.harness.mesh import inspect_mesh, signed_volume

HAVE_OPENSCAD = shutil.which("openscad") is not None
needs_openscad = pytest.mark.skipif(not HAVE_OPENSCAD, reason="the openscad program is not "
                                    "installed (Debian package openscad)")


# ------------------------------------------------------------------ the documented rule
@pytest.mark.parametrize("r, fn, fs, fa, expected", [
    (10.0, 0, 2, 12, 30),        # 360/12 = 30 < 2 pi 10 / 2 = 31.4
    (1.0, 0, 2, 12, 5),          # 2 pi / 2 = 3.14, at least 5
    (5.0, 0, 0.5, 12, 30),       # min(30, 62.8)
    (5.0, 0, 2, 5, 16),          # ceil(min(72, 15.7))
    (5.0, 7.9, 2, 12, 7),        # $fn is truncated
    (5.0, 2.0, 2, 12, 3),        # at least 3
    (1e-7, 50, 2, 12, 3),        # below the grid: 3 whatever $fn says
])
def test_fragment_count_follows_openscads_rule(r, fn, fs, fa, expected):
    assert tessellate.fragments(r, fn, fs, fa) == expected


@pytest.mark.parametrize("fn", [3, 5, 8, 30, 33])
def test_sphere_has_rings_of_fragments_and_no_pole_vertex(fn):
    V, F = tessellate.sphere(2.0, fn=fn)
    rings = (fn + 1) // 2
    assert len(V) == fn * rings
    assert len(F) == 2 * (fn - 2) + 2 * fn * (rings - 1)
    assert np.abs(V[:, 2]).max() < 2.0                 # no vertex on a pole
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), 2.0)
    rep = inspect_mesh(V, F)
    assert rep.closed and rep.oriented and rep.volume > 0


@pytest.mark.parametrize("r1, r2, center", [(1.0, 1.0, False), (2.0, 0.0, True), (0.0, 1.5, False),
                                            (2.0, 1.0, True)])
def test_cylinder_counts_and_extent(r1, r2, center):
    n = tessellate.fragments(max(r1, r2), 0, 2, 12)
    V, F = tessellate.cylinder(3.0, r1, r2, center)
    rings = (r1 > 0) + (r2 > 0)
    assert len(V) == n * rings + (2 - rings)           # an apex is one vertex
    assert len(F) == rings * (n - 2) + n * (2 if r1 > 0 and r2 > 0 else 1)
    assert (V[:, 2].min(), V[:, 2].max()) == ((-1.5, 1.5) if center else (0.0, 3.0))
    rep = inspect_mesh(V, F)
    assert rep.closed and rep.oriented and rep.volume > 0


def test_a_square_circle_has_exact_corners():
    V, _ = tessellate.cylinder(1.0, 1.0, 1.0, fn=4)
    assert sorted(map(tuple, np.round(V[V[:, 2] == 0][:, :2], 0))) == \
        [(-1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (1.0, 0.0)]
    assert set(V[:, :2].ravel().tolist()) <= {0.0, 1.0, -1.0}  # exactly, not 6e-17


def test_degenerate_primitives_are_empty():
    assert tessellate.cube([1, 0, 1]) is None
    assert tessellate.sphere(0.0) is None
    assert tessellate.cylinder(0.0, 1, 1) is None
    assert tessellate.cylinder(1.0, 0, 0) is None


# ------------------------------------------------------------------ against OpenSCAD itself
def _openscad_off(tmp_path, body: str) -> tuple[np.ndarray, int]:
    src = tmp_path / "prim.scad"
    src.write_text(body + "\n")
    out = tmp_path / "prim.off"
    run_openscad([str(src)], out)
    lines = [ln.split() for ln in out.read_text().splitlines() if ln.strip()]
    head = lines[0]
    nv, nf = (int(head[1]), int(head[2])) if len(head) > 1 else (int(lines[1][0]), int(lines[1][1]))
    start = 1 if len(head) > 1 else 2
    V = np.array([[float(x) for x in ln[:3]] for ln in lines[start:start + nv]])
    tris = sum(int(ln[0]) - 2 for ln in lines[start + nv:start + nv + nf])
    return V, tris


def _six_digits(V: np.ndarray) -> set:
    # OpenSCAD's OFF prints 6 significant digits; compare positions at that precision
    return {tuple(float(f"{c:.6g}") + 0.0 for c in v) for v in np.asarray(V)}


@needs_openscad
@pytest.mark.parametrize("scad, ours", [
    ("sphere(r = 10);", lambda: tessellate.sphere(10.0)),
    ("sphere(r = 1, $fn = 7);", lambda: tessellate.sphere(1.0, fn=7)),
    ("sphere(r = 3, $fa = 5, $fs = 0.5);", lambda: tessellate.sphere(3.0, fs=0.5, fa=5)),
    ("sphere(r = 0.5, $fs = 0.1);", lambda: tessellate.sphere(0.5, fs=0.1)),
    ("cylinder(h = 4, r = 10);", lambda: tessellate.cylinder(4.0, 10.0, 10.0)),
    ("cylinder(h = 4, r1 = 3, r2 = 0, center = true, $fn = 9);",
     lambda: tessellate.cylinder(4.0, 3.0, 0.0, True, fn=9)),
    ("cylinder(h = 2, r1 = 1, r2 = 4, $fa = 7, $fs = 1);",
     lambda: tessellate.cylinder(2.0, 1.0, 4.0, fs=1, fa=7)),
    ("cube(size = [1, 2, 3], center = true);", lambda: tessellate.cube([1, 2, 3], True)),
])
def test_tessellation_equals_openscads(tmp_path, scad, ours):
    V_ref, tris_ref = _openscad_off(tmp_path, scad)
    V, F = ours()
    assert len(V) == len(V_ref)
    assert len(F) == tris_ref
    assert _six_digits(V) == _six_digits(V_ref)


# ------------------------------------------------------------------ the case kinds
SCAD = """
difference() {
    cube([20, 20, 10], center = true);
    cylinder(h = 30, r = 5, center = true, $fn = 24);
    hull() { translate([8, 8, 0]) sphere(r = 1, $fn = 8); translate([-8, 8, 0]) sphere(r = 1, $fn = 8); }
}
"""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CSGBENCH_OPENSCAD_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@needs_openscad
def test_scad_case_end_to_end(tmp_path, cache):
    from csgbench.cases import build_case
    from csgbench.harness.measure import evaluate_job
    src = tmp_path / "part.scad"
    src.write_text(SCAD)
    spec = f"scad:file={src}"
    inst = build_case(spec)
    assert inst.stats["n_primitives"] == 3
    assert inst.facts["rendered_leaves"] == 1 and inst.facts["rendered_kinds"] == {"hull": 1}
    assert any(cache.rglob("*.csg")) and any(cache.rglob("*.npz"))   # cached under the cache dir
    ours = evaluate_job({"case": spec}, "manifold3d", warmup=0)
    theirs = evaluate_job({"case": spec}, "openscad", warmup=0)
    assert ours["status"] == "ok" and theirs["status"] == "ok", (ours.get("error"), theirs.get("error"))
    assert ours["params"]["rendered_leaves"] == 1
    # a box minus a 24-gon prism minus a hull: the same solid from both engines
    prism = 0.5 * 24 * 25 * math.sin(2 * math.pi / 24) * 10
    assert 4000 - prism - 200 < ours["volume"] < 4000 - prism
    assert theirs["volume"] == pytest.approx(ours["volume"], rel=1e-6)


@needs_openscad
def test_a_program_openscad_rejects_is_invalid_input_with_its_message(tmp_path, cache):
    from csgbench.harness.measure import evaluate_job
    src = tmp_path / "broken.scad"
    src.write_text("cube([1, 2, 3]\n")
    rec = evaluate_job({"case": f"scad:file={src}"}, "manifold3d", warmup=0)
    assert rec["status"] == "invalid_input"
    assert "openscad rejects" in rec["error"] and "Parser error" in rec["error"]


def test_missing_file_and_single_leaf_are_skipped(tmp_path, cache):
    from csgbench.cases import Skip, build_case
    with pytest.raises(Skip, match="not found"):
        build_case(f"csg:file={tmp_path / 'nope.csg'}")
    one = tmp_path / "one.csg"
    one.write_text("group() { multmatrix([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) "
                   "{ cube(size = 1); } }")
    with pytest.raises(Skip, match="single leaf"):
        build_case(f"csg:file={one}")


def test_csg_imports_off_polygons_as_fans_relative_to_the_file(tmp_path, cache):
    from csgbench.cases import build_case
    (tmp_path / "sub").mkdir()
    quad_box = ["OFF", "8 6 0"] + [f"{x} {y} {z}" for z in (0, 1) for y in (0, 1) for x in (0, 1)] + [
        "4 0 2 3 1", "4 4 5 7 6", "4 0 1 5 4", "4 2 6 7 3", "4 0 4 6 2", "4 1 3 7 5"]
    (tmp_path / "sub" / "box.off").write_text("\n".join(quad_box) + "\n")
    V, F = read_off(tmp_path / "sub" / "box.off")
    assert len(F) == 12 and signed_volume(V, F) == pytest.approx(1.0)
    scene = tmp_path / "sub" / "scene.csg"
    scene.write_text('difference() { cube(size = [3, 3, 3]); import(file = "box.off"); }')
    inst = build_case(f"csg:file={scene}")
    assert inst.stats == {"n_primitives": 2, "faces_total": 24, "faces_min": 12, "faces_max": 12}
    assert inst.facts["rendered_leaves"] == 0


# ------------------------------------------------------------------ the report's table
def test_real_scenes_table_has_every_scene_with_each_evaluators_cell(tmp_path):
    import json
    from csgbench.harness.report.context import Context
    from csgbench.harness.report.load import load_results
    from csgbench.harness.report.real_scenes import real_scene_tables
    sprocket = "csg:file=thingicsg/QuickCSG/Sprocket/sprocket.csg"
    flat = "scad:file=thingicsg/OpenSCAD/example015.scad"
    base = {"kind": "run", "repeat": 0, "timeout_s": 60.0}
    recs = [
        dict(base, case="csg", case_spec=sprocket, evaluator="ncsg", status="ok", wall_s=0.25,
             tris_out=19064, n_primitives=52, faces_total=11808,
             params={"file": sprocket[9:], "rendered_leaves": 0}),
        dict(base, case="csg", case_spec=sprocket, evaluator="cgal-nef", status="tle",
             error="over the time limit", n_primitives=52, faces_total=11808,
             params={"file": sprocket[9:], "rendered_leaves": 0}),
        dict(base, case="scad", case_spec=flat, evaluator="ncsg", status="skipped",
             error="the program's 3-D object is empty (2-D: ...)"),
    ]
    path = tmp_path / "r.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in recs))
    ours, published = real_scene_tables(Context.from_data(load_results([path])))
    rows = {r[0]: dict(zip(ours.columns, r)) for r in ours.rows}
    assert set(rows) == {"QuickCSG/Sprocket/sprocket.csg", "OpenSCAD/example015.scad"}
    s = rows["QuickCSG/Sprocket/sprocket.csg"]
    assert (s["Primitives"], s["Input triangles"], s["Rendered leaves"]) == ("52", "11808", "0")
    assert s["ncsg"] == "0.25 s, 19064 tris" and s["cgal-nef"] == "TLE"
    assert "0.069 (QuickCSG (single core))" in s["QuickCSG published (s)"]
    skipped = rows["OpenSCAD/example015.scad"]       # no evaluator ran it: still a row
    assert skipped["ncsg"] == "skipped" and "2-D" in skipped["Not run because"]
    assert published.published and "2.7 GHz" in published.caption
    assert {r[0] for r in published.rows} >= {"Sprocket", "T1 (thingiCSG T1)", "Organic"}


def test_without_openscad_scad_cases_are_skipped_and_the_evaluator_unavailable(tmp_path, cache,
                                                                             monkeypatch):
    from csgbench.cases import Skip, build_case
    from csgbench.harness.evaluator import Unavailable
    from csgbench.harness.registry import get_evaluator
    monkeypatch.setenv("CSGBENCH_OPENSCAD", str(tmp_path / "no-such-openscad"))
    src = tmp_path / "p.scad"
    src.write_text("union() { cube(1); sphere(1); }\n")
    with pytest.raises(Skip, match="openscad program is not installed"):
        build_case(f"scad:file={src}")
    with pytest.raises(Unavailable, match="openscad program is not installed"):
        get_evaluator("openscad").check_available()


def test_thingicsg_suite_lists_programs_but_not_included_files(tmp_path, monkeypatch):
    from csgbench.cases import Skip, build_case
    from csgbench.harness.suites import QUICKCSG_CASES, SUITES, thingicsg_programs
    for rel in ("Basic/a.scad", "Basic/lib/inc.scad", "Presentation/MCAD/gears.scad", "b.scad",
                "Basic/notes.txt"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("cube(1);\n")
    monkeypatch.setenv("CSGBENCH_THINGICSG", str(tmp_path))
    assert thingicsg_programs() == ("scad:file=thingicsg/Basic/a.scad", "scad:file=thingicsg/b.scad")
    monkeypatch.setenv("CSGBENCH_THINGICSG", str(tmp_path / "missing"))
    (only,) = thingicsg_programs()
    with pytest.raises(Skip, match="thingiCSG folder .*missing.*CSGBENCH_THINGICSG"):
        build_case(only)
    with pytest.raises(Skip, match="thingiCSG folder"):
        build_case(QUICKCSG_CASES[0])
    assert len(QUICKCSG_CASES) == 7 and set(QUICKCSG_CASES) <= set(SUITES["full"].cases)
    assert QUICKCSG_CASES[1] in SUITES["default"].cases
    assert any(c.startswith("scad:") for c in SUITES["default"].cases)


def test_the_evaluator_writes_a_tree_nested_500_deep_without_recursion():
    from csgbench.baselines.openscad import tree_to_csg
    from csgbench.harness.tree import Primitive, Union
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    tree = Primitive("t0", V, F)
    for k in range(1, 500):
        tree = Union([tree, Primitive(f"t{k}", V + k, F)])
    text = tree_to_csg(tree)
    assert text.count("union() {") == 499 and text.count("polyhedron(") == 500
    assert text.count("{") == text.count("}")
    # the first leaf is innermost: all 499 unions open before it
    assert text[:text.index("polyhedron(")].count("union() {") == 499


@pytest.mark.skipif(shutil.which("openscad") is None, reason="needs the openscad program")
def test_the_evaluator_fails_with_a_reason_when_openscads_export_loses_the_result(tmp_path):
    from csgbench.baselines.openscad import Openscad
    from csgbench.harness.evaluator import EvaluationError
    from csgbench.harness.tree import Intersection, Primitive
    # a unit cube and a small tetrahedron inside it, 1e9 from the origin: openscad's Nef
    # result is not empty, but its float32 STL export collapses every triangle
    cube_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                       [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float) + 1e9
    cube_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                       [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    tet_V = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]]) + 1e9 + 0.25
    tet_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    ev = Openscad()
    job = ev.compute(ev.prepare(Intersection([Primitive("cube", cube_V, cube_F),
                                              Primitive("tet", tet_V, tet_F)])))
    with pytest.raises(EvaluationError, match="exported 0 triangles"):
        ev.finish(job)
