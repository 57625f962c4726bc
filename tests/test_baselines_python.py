"""The Python baselines (manifold3d, libigl, libigl-nary) on tiny scenes made here.

Every result must be closed and oriented; volumes agree between evaluators (1e-6 relative,
manifold being tolerance-based), equal the analytic value for boxes, and libigl (incremental)
and libigl-nary (one arrangement) agree to 1e-9 with Hausdorff distance ~0.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from csgbench.harness.evaluator import Unavailable, Unsupported
from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.registry import get_evaluator
from csgbench.harness.tree import (Complement, Difference, Intersection, Primitive, Union, bind,
                          format_tree, parse_tree)

NAMES = ["manifold3d", "libigl", "libigl-nary"]


# ---------------------------------------------------------------- meshes
def box(lo, hi):
    """Axis-aligned box, outward-facing triangles."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    V = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                  for z in (lo[2], hi[2])])
    # vertex 4*i + 2*j + k is (x_i, y_j, z_k)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return V, F


def uv_sphere(center, r, n_lat=10, n_lon=16, phase=0.0):
    """A closed, outward-oriented UV sphere (two poles, ``n_lat - 1`` rings)."""
    c = np.asarray(center, float)
    V = [c + [0, 0, r]]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon + phase
            V.append(c + r * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph),
                                       np.cos(th)]))
    V.append(c + [0, 0, -r])
    ring = lambda i, j: 1 + (i - 1) * n_lon + (j % n_lon)  # noqa: E731
    bottom = len(V) - 1
    F = []
    for j in range(n_lon):
        F.append([0, ring(1, j), ring(1, j + 1)])
        F.append([bottom, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)])
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b = ring(i, j), ring(i, j + 1)
            c_, d = ring(i + 1, j), ring(i + 1, j + 1)
            F += [[a, c_, d], [a, d, b]]
    return np.array(V), np.array(F)


def test_uv_sphere_is_valid():
    V, F = uv_sphere([0, 0, 0], 1.0)
    rep = inspect_mesh(V, F)
    assert rep.closed and rep.oriented and rep.manifold and 3.5 < rep.volume < 4 / 3 * np.pi


MESHES = {
    "A": box([0, 0, 0], [1, 1, 1]),
    "B": box([0.5, 0.5, 0.5], [1.5, 1.5, 1.5]),
    "Touch": box([1, 0, 0], [2, 1, 1]),         # shares the face x = 1 with A
    "Far": box([5, 5, 5], [6, 6, 6]),
    "A2": box([0, 0, 0], [1, 1, 1]),            # a copy of A under another name
    "S": uv_sphere([1, 1, 1], 0.6),
    "Sin": uv_sphere([0.5, 0.5, 0.5], 0.3),      # strictly inside A
    "S1": uv_sphere([0, 0, 0], 1.0, phase=0.1),
    "S2": uv_sphere([0.9, 0, 0], 1.0, phase=0.2),
    "S3": uv_sphere([0.45, 0.8, 0.1], 1.0, phase=0.3),
    "C": box([0.2, -0.3, 0.25], [0.7, 1.3, 0.8]),
    "D": uv_sphere([0.5, 0.3, 0.5], 0.55, phase=0.05),
}
VOL = {k: inspect_mesh(*v).volume for k, v in MESHES.items()}


def tree(text):
    return bind(parse_tree(text), MESHES)


def evaluator(name):
    try:
        ev = get_evaluator(name)
        ev.check_available()
    except Unavailable as exc:
        pytest.skip(str(exc))
    return ev


def run(name, text):
    ev = evaluator(name)
    r = ev.evaluate(tree(text))
    rep = inspect_mesh(r.V, r.F)
    assert rep.closed and rep.oriented, (name, text, rep)
    assert rep.degenerate_faces == 0
    return r, rep


def hausdorff(V1, F1, V2, F2):
    """Symmetric vertex-to-surface distance (a lower bound of the Hausdorff distance that is
    exact for polyhedra meeting at vertices: enough to tell equal surfaces)."""
    import igl
    d1 = igl.point_mesh_squared_distance(V1, V2, F2)[0]
    d2 = igl.point_mesh_squared_distance(V2, V1, F1)[0]
    return float(np.sqrt(max(d1.max(), d2.max())))


def drop_zero_volume_shells(V, F, tol=1e-12):
    """``(V, F, n)``: the mesh without its edge-connected components of |volume| <= tol."""
    import igl
    if len(F) == 0:
        return V, F, 0
    comp = np.asarray(igl.facet_components(F)[1]).ravel()
    keep = np.ones(len(F), dtype=bool)
    n = 0
    for c in np.unique(comp):
        m = comp == c
        if abs(inspect_mesh(V, F[m]).volume) <= tol:
            keep &= ~m
            n += 1
    F = F[keep]
    used, inv = np.unique(F.reshape(-1), return_inverse=True)
    return V[used], inv.reshape(-1, 3), n


# ---------------------------------------------------------------- scenes
ANALYTIC = {
    "A + B": 1.875, "A * B": 0.125, "A - B": 0.875, "B - A": 0.875,
    "A + Touch": 2.0, "A - Touch": 1.0, "A + B + Touch": 2.75,
    "A + A2": 1.0, "A * A2": 1.0, "A - Sin": 1.0 - VOL["Sin"],
    "A + Far": 2.0, "A * ~B": 0.875, "A - ~B": 0.125,
}
SCENES = list(ANALYTIC) + ["A - S", "S1 + S2 + S3", "S1 * S2 * S3", "(A + B) - C * D",
                           "(S1 + A) - (S2 * B) - D", "A * ~(S + C)", "A * (B + ~D)"]


@pytest.mark.parametrize("text", SCENES)
def test_scene_volumes_agree(text):
    results = {}
    for name in NAMES:
        try:
            ev = get_evaluator(name)
            ev.check_available()
        except Unavailable:
            continue
        results[name] = run(name, text)
    if not results:
        pytest.skip("no Python baseline available")
    vols = {n: rep.volume for n, (_, rep) in results.items()}
    ref = max(abs(v) for v in vols.values())
    assert ref > 0.01, vols
    for n, v in vols.items():
        assert abs(v - next(iter(vols.values()))) <= 1e-6 * ref, (text, vols)
        assert not results[n][0].unbounded
        if text in ANALYTIC and "Sin" not in text:
            assert v == ANALYTIC[text], (n, text, v)   # boxes: exact, every evaluator
        elif text in ANALYTIC:
            assert v == pytest.approx(ANALYTIC[text], rel=1e-12), (n, text, v)
    if "libigl" in results and "libigl-nary" in results:
        (r1, p1), (r2, p2) = results["libigl"], results["libigl-nary"]
        assert abs(p1.volume - p2.volume) <= 1e-9 * ref, (text, p1.volume, p2.volume)
        assert hausdorff(r1.V, r1.F, r2.V, r2.F) <= 1e-12 * (1 + np.abs(r1.V).max())


@pytest.mark.parametrize("text", ["A * Far", "A - A", "A - A2", "A * Touch", "Sin - A",
                                  "A * ~A", "(A * Far) + (Sin - A)"])
@pytest.mark.parametrize("name", NAMES)
def test_empty_result_is_ok(name, text):
    r, rep = run(name, text)
    assert len(r.F) == 0 and not r.unbounded, (name, text, rep)


# ---------------------------------------------------------------- complements
def test_nary_complement_cases():
    ev = evaluator("libigl-nary")
    r = ev.evaluate(tree("~A"))
    rep = inspect_mesh(r.V, r.F)
    assert r.unbounded and rep.closed and rep.oriented
    # The faces are turned toward the complement of the set, i.e. into A.
    assert rep.volume == pytest.approx(-1.0, rel=1e-12)
    r = ev.evaluate(tree("A + ~A"))
    assert r.unbounded and len(r.F) == 0          # all of space
    r = ev.evaluate(tree("~A * ~B"))               # the outside of A + B
    assert r.unbounded and inspect_mesh(r.V, r.F).volume == pytest.approx(-1.875, rel=1e-12)
    r = ev.evaluate(tree("A * ~B"))
    assert not r.unbounded and inspect_mesh(r.V, r.F).volume == pytest.approx(0.875, rel=1e-12)


@pytest.mark.parametrize("name", ["manifold3d", "libigl"])
@pytest.mark.parametrize("text", ["A + ~B", "~A", "~A * ~B"])
def test_bounded_only_evaluators_refuse_unbounded(name, text):
    ev = evaluator(name)
    with pytest.raises(Unsupported, match="unbounded"):
        ev.evaluate(tree(text))


def test_nary_counters_and_phases():
    r, _ = run("libigl-nary", "A + B + Touch")
    assert set(r.phases) == {"remesh", "cells", "winding", "extract"}
    assert all(t >= 0 for t in r.phases.values())
    assert r.counters["cells"] >= 4 and r.counters["arrangement_faces"] >= 36
    assert r.counters["primitives"] == 3


def test_repeated_leaf_is_one_primitive():
    r, rep = run("libigl-nary", "(A + B) - A")
    assert r.counters["primitives"] == 2
    assert rep.volume == pytest.approx(0.875, rel=1e-12)


# ---------------------------------------------------------------- random trees: libigl == nary
def _random_tree(rng, leaves, depth):
    if depth == 0 or rng.random() < 0.3:
        node = leaves[int(rng.integers(len(leaves)))]
    else:
        cls = [Union, Intersection, Difference][int(rng.integers(3))]
        node = cls(*[_random_tree(rng, leaves, depth - 1) for _ in range(int(rng.integers(2, 4)))])
    return Complement(node) if rng.random() < 0.15 else node


@pytest.mark.parametrize("seed", range(int(os.environ.get("CSGBENCH_RANDOM_TREES", "8"))))
def test_random_trees_libigl_matches_nary(seed):
    """Random trees of boxes and spheres, repeated leaves and complements included (set
    CSGBENCH_RANDOM_TREES for more than 8)."""
    from csgbench.harness.complements import is_unbounded
    rng = np.random.default_rng(seed)
    leaves = []
    for k in range(4):
        lo = rng.uniform(-1, 0.5, 3)
        if k % 2:
            leaves.append(Primitive(f"b{k}", *box(lo, lo + rng.uniform(0.4, 1.2, 3))))
        else:
            leaves.append(Primitive(f"s{k}", *uv_sphere(lo + 0.4, rng.uniform(0.3, 0.7), 6, 8,
                                                        phase=rng.uniform())))
    t = _random_tree(rng, leaves, 3)
    while is_unbounded(t):
        t = _random_tree(rng, leaves, 3)
    inc, nary = evaluator("libigl"), evaluator("libigl-nary")
    r1, r2 = inc.evaluate(t), nary.evaluate(t)
    p1, p2 = inspect_mesh(r1.V, r1.F), inspect_mesh(r2.V, r2.F)
    assert p1.closed and p1.oriented and p2.closed and p2.oriented
    assert not r2.unbounded
    assert abs(p1.volume - p2.volume) <= 1e-9 * max(1.0, abs(p1.volume)), format_tree(t)
    # The incremental route can leave zero-volume sliver shells where a primitive used
    # earlier in the tree is used again (seeds 1, 14, 66, 77 of 80: up to 9 shells of volume
    # ~1e-18, up to ~1 away from the true surface): each step's output is rounded, so a later
    # operation on the same surface no longer meets it exactly. Compare without them; the
    # arrangement route has none.
    try:  # manifold3d, when present, agrees in volume (it is tolerance-based: 1e-6)
        man = get_evaluator("manifold3d")
        man.check_available()
    except Unavailable:
        man = None
    if man is not None:
        p3 = inspect_mesh(*(lambda r: (r.V, r.F))(man.evaluate(t)))
        assert p3.closed and p3.oriented
        assert abs(p3.volume - p2.volume) <= 1e-6 * max(1.0, abs(p2.volume)), format_tree(t)
    V1, F1, slivers = drop_zero_volume_shells(r1.V, r1.F)
    assert drop_zero_volume_shells(r2.V, r2.F)[2] == 0, format_tree(t)
    if len(F1) and len(r2.F):
        assert hausdorff(V1, F1, r2.V, r2.F) <= 1e-12, (format_tree(t), slivers)
    else:
        assert len(F1) == len(r2.F) == 0, format_tree(t)


# ---------------------------------------------------------------- evaluator metadata
@pytest.mark.parametrize("name", NAMES)
def test_metadata(name):
    ev = evaluator(name)
    assert ev.name == name
    assert ev.version() not in ("", "unknown")
    caps = ev.capabilities
    assert caps.complement == (name == "libigl-nary")
    assert caps.nary == (name != "libigl")
    assert caps.exact == (name != "manifold3d")


def test_unbound_tree_is_refused():
    for name in NAMES:
        ev = evaluator(name)
        with pytest.raises(ValueError, match="no mesh"):
            ev.prepare(parse_tree("a + b"))


def test_manifold_rejects_open_primitive_by_name():
    from csgbench.harness.evaluator import EvaluationError
    ev = evaluator("manifold3d")
    V, F = MESHES["A"]
    with pytest.raises(EvaluationError, match="'open'"):
        ev.evaluate(Union(Primitive("open", V, F[:-1]), Primitive("B", *MESHES["B"])))


class _FakeManifold3:
    """manifold3d 3.x's way: the constructor returns an empty Manifold with a status."""
    class Error:
        class _St:
            def __init__(self, name):
                self.name = name
        NoError = _St("NoError")
        NotManifold = _St("NotManifold")

    class Manifold:
        def __init__(self, mesh):
            pass

        def status(self):
            return _FakeManifold3.Error.NotManifold


class _FakeManifold4(_FakeManifold3):
    """manifold3d 4.x's way: the constructor raises ``ManifoldError``."""
    class ManifoldError(Exception):
        pass

    class Manifold:
        def __init__(self, mesh):
            raise _FakeManifold4.ManifoldError("Not manifold")


@pytest.mark.parametrize("fake", [_FakeManifold3, _FakeManifold4], ids=["status-3.x", "raise-4.x"])
def test_manifold_rejection_message_is_the_same_for_status_and_exception(fake):
    from csgbench.baselines.manifold import _build_manifold
    from csgbench.harness.evaluator import EvaluationError
    with pytest.raises(EvaluationError) as info:
        _build_manifold(fake, mesh=None, k=3, name="open")
    assert str(info.value) == "manifold3d: primitive 3 'open' rejected: status NotManifold"


def test_manifold_other_exceptions_are_not_taken_for_a_rejection():
    class Broken(_FakeManifold4):
        class Manifold:
            def __init__(self, mesh):
                raise TypeError("bad argument")
    with pytest.raises(TypeError):
        from csgbench.baselines.manifold import _build_manifold
        _build_manifold(Broken, mesh=None, k=0, name="x")


@pytest.mark.parametrize("name, module", [("manifold3d", "manifold3d"),
                                          ("libigl", "igl.copyleft.cgal"),
                                          ("libigl-nary", "igl.copyleft.cgal")])
def test_missing_library_is_unavailable_not_a_crash(monkeypatch, name, module):
    # A None entry in sys.modules makes the import raise ImportError, as if not installed.
    monkeypatch.setitem(__import__("sys").modules, module, None)
    ev = get_evaluator(name)            # the module imports without the library
    with pytest.raises(Unavailable, match=module):
        ev.check_available()


def test_coincident_faces_cancel():
    # A and Touch share the face x = 1: their intersection is only that face, which the
    # arrangement sees as two opposite coincident walls that must cancel.
    r, _ = run("libigl-nary", "A * Touch")
    assert len(r.F) == 0 and r.counters["cancelled_coincident_faces"] > 0
    r, rep = run("libigl-nary", "A + Touch")
    assert rep.manifold and rep.volume == 2.0 and rep.n_faces <= 24
