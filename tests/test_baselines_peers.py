"""The peers: kigumi (Barki et al.'s algorithm), MeshLib and trueform, on tiny scenes.

Box-only scenes have exact volumes (every coordinate is a double, and a float32 too, so
MeshLib's rounding does not move them). Each test names the behaviour it checks; the
capabilities each evaluator declares are checked here against what it does. A library that
is not installed (or, for kigumi, not built) skips its tests with the reason.
"""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.harness.evaluator import EvaluationError, Unavailable, Unsupported
from csgbench.harness.mesh import inspect_mesh, signed_volume
from csgbench.harness.registry import describe, evaluator_names, get_evaluator
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union

from .test_baselines_cgal import box, box_mesh, uv_sphere


def _available(name: str) -> tuple[bool, str]:
    info = describe(name)
    return info.available, info.reason


def _needs(name: str):
    ok, why = _available(name)
    return pytest.mark.skipif(not ok, reason=f"{name} unavailable: {why}")


needs_kigumi = _needs("kigumi")
needs_meshlib = _needs("meshlib")
needs_trueform = _needs("trueform")


def _volume(res) -> float:
    return signed_volume(res.V, res.F) if len(res.F) else 0.0


def _closed(res) -> bool:
    return inspect_mesh(res.V, res.F).closed


def _nonmanifold_two_boxes() -> Primitive:
    """Two unit boxes sharing one edge, as one mesh: that edge has four faces."""
    V1, F1 = box_mesh((0, 0, 0), (1, 1, 1))
    V2, F2 = box_mesh((1, 1, 0), (2, 2, 1))
    V, inv = np.unique(np.vstack([V1, V2]), axis=0, return_inverse=True)
    F = inv.reshape(-1)[np.vstack([F1, F2 + 8])]
    return Primitive("two_boxes", V, F)


A = box("a", (0, 0, 0), (1, 1, 1))
B = box("b", (0.5, 0.5, 0.5), (2, 2, 2))          # volume 3.375, overlap with A 0.125
C = box("c", (-1, -1, -1), (0.25, 0.25, 0.25))    # overlap with A 0.015625
SLAB = box("slab", (0.5, 0.5, 0.25), (1.5, 1.5, 0.75))


def test_the_three_peers_are_registered_with_capabilities():
    names = evaluator_names()
    for name in ("kigumi", "meshlib", "trueform"):
        assert name in names
        caps = describe(name).capabilities
        assert set(caps) >= {"nary", "complement", "unbounded_input", "nonmanifold_input",
                             "exact", "threads"}
    assert describe("kigumi").capabilities["complement"] is True
    assert describe("meshlib").capabilities["exact"] is False
    assert describe("trueform").capabilities["nary"] is True


# ------------------------------------------------------------------------------- kigumi
@needs_kigumi
def test_kigumi_union_of_boxes_has_the_exact_volume_and_is_closed():
    res = get_evaluator("kigumi").evaluate(Union(A, B))
    assert _volume(res) == pytest.approx(1 + 3.375 - 0.125, abs=1e-12)
    assert not res.unbounded and _closed(res)


@needs_kigumi
def test_kigumi_folds_an_nary_difference_pairwise():
    res = get_evaluator("kigumi").evaluate(Difference(A, B, C))
    assert _volume(res) == pytest.approx(1 - 0.125 - 0.015625, abs=1e-12)
    assert res.counters["binary_booleans"] == 2


@needs_kigumi
def test_kigumi_complement_is_unbounded_with_inward_faces():
    res = get_evaluator("kigumi").evaluate(Complement(A))
    assert res.unbounded
    assert _volume(res) == pytest.approx(-1.0, abs=1e-12)
    assert res.counters["complements"] == 1


@needs_kigumi
def test_kigumi_gives_the_universe_and_the_empty_set_as_empty_meshes():
    ev = get_evaluator("kigumi")
    universe = ev.evaluate(Union(A, Complement(A)))
    assert len(universe.F) == 0 and universe.unbounded
    empty = ev.evaluate(Intersection(A, Complement(A)))
    assert len(empty.F) == 0 and not empty.unbounded
    disjoint = ev.evaluate(Intersection(A, box("far", (5, 5, 5), (6, 6, 6))))
    assert len(disjoint.F) == 0 and not disjoint.unbounded


@needs_kigumi
def test_kigumi_reads_an_inside_out_primitive_as_the_unbounded_set():
    inside_out = Primitive("a_inv", A.V, A.F[:, ::-1].copy())
    big = box("big", (-1, -1, -1), (2, 2, 2))
    ev = get_evaluator("kigumi")
    assert ev.capabilities.unbounded_input
    res = ev.evaluate(Intersection(inside_out, big))
    assert _volume(res) == pytest.approx(27 - 1, abs=1e-12) and not res.unbounded
    alone = ev.evaluate(inside_out)
    assert alone.unbounded


@needs_kigumi
def test_kigumi_takes_a_nonmanifold_primitive():
    ev = get_evaluator("kigumi")
    assert ev.capabilities.nonmanifold_input
    nm = _nonmanifold_two_boxes()
    assert _volume(ev.evaluate(Union(nm, SLAB))) == pytest.approx(2.25, abs=1e-12)
    assert _volume(ev.evaluate(Intersection(nm, SLAB))) == pytest.approx(0.25, abs=1e-12)


@needs_kigumi
def test_kigumi_refuses_a_degenerate_face_as_unsupported_naming_the_primitive():
    V = np.vstack([A.V, [[0.5, 0.0, 0.0]]])
    F = np.vstack([A.F, [[0, 4, 8]]])            # three collinear points: zero area
    with pytest.raises(Unsupported, match=r"primitive 0 'deg'.*1 degenerate.*kigumi requires"):
        get_evaluator("kigumi").evaluate(Union(Primitive("deg", V, F), B))


@needs_kigumi
def test_kigumi_uses_the_requested_thread_count_and_reports_it():
    res = get_evaluator("kigumi").evaluate(Union(A, B), threads=1)
    assert res.threads == 1
    assert "CGAL" in get_evaluator("kigumi").version()


@needs_kigumi
def test_kigumi_agrees_with_cgal_nef_on_curved_operands():
    nef = describe("cgal-nef")
    if not nef.available:
        pytest.skip(f"cgal-nef unavailable: {nef.reason}")
    tree = Difference(uv_sphere("s", (0, 0, 0), 1.0), uv_sphere("t", (0.6, 0.1, 0.2), 0.7))
    got = get_evaluator("kigumi").evaluate(tree)
    ref = get_evaluator("cgal-nef").evaluate(tree)
    assert _volume(got) == pytest.approx(_volume(ref), rel=1e-12)


def test_kigumi_unavailable_says_how_to_build_it(monkeypatch):
    import importlib

    import csgbench.baselines.kigumi as kg

    real = importlib.import_module

    def no_module(name, *a, **k):
        if name == "csgbench.baselines._kigumi":
            raise ImportError("not built")
        return real(name, *a, **k)

    monkeypatch.setattr(kg.importlib, "import_module", no_module)
    with pytest.raises(Unavailable, match=r"kigumi: .*make build"):
        kg.Kigumi().check_available()


# ------------------------------------------------------------------------------ meshlib
@needs_meshlib
def test_meshlib_folds_an_nary_union_pairwise_with_the_right_volume():
    res = get_evaluator("meshlib").evaluate(Union(A, B, C))
    vol_c = 1.25 ** 3
    assert _volume(res) == pytest.approx(1 + 3.375 + vol_c - 0.125 - 0.015625, rel=1e-6)
    assert res.counters["binary_booleans"] == 2
    assert _closed(res) and res.threads >= 1


@needs_meshlib
def test_meshlib_output_drops_the_faces_its_boolean_deleted():
    # Cutting curved operands leaves deleted faces in MeshLib's id space; none may come out.
    tree = Difference(uv_sphere("s", (0, 0, 0), 1.0), uv_sphere("t", (0.6, 0.1, 0.2), 0.7))
    res = get_evaluator("meshlib").evaluate(tree)
    info = inspect_mesh(res.V, res.F)
    assert info.degenerate_faces == 0 and info.closed and info.oriented and info.manifold


@needs_meshlib
def test_meshlib_rewrites_bounded_complements_and_refuses_unbounded_trees():
    ev = get_evaluator("meshlib")
    res = ev.evaluate(Intersection(A, Complement(B)))     # = A - B
    assert _volume(res) == pytest.approx(1 - 0.125, rel=1e-6)
    with pytest.raises(Unsupported, match="meshlib"):
        ev.evaluate(Complement(A))


@needs_meshlib
def test_meshlib_reports_its_own_error_on_a_nonmanifold_primitive():
    ev = get_evaluator("meshlib")
    assert not ev.capabilities.nonmanifold_input
    with pytest.raises(EvaluationError, match=r"^meshlib: "):
        ev.evaluate(Union(_nonmanifold_two_boxes(), SLAB))


@needs_meshlib
def test_meshlib_refuses_out_of_range_indices_naming_the_primitive():
    F = A.F.copy()
    F[0, 0] = 99
    with pytest.raises(EvaluationError, match=r"primitive 0 'bad'.*out of range"):
        get_evaluator("meshlib").evaluate(Union(Primitive("bad", A.V, F), B))


# ----------------------------------------------------------------------------- trueform
@needs_trueform
def test_trueform_evaluates_an_nary_tree_in_one_arrangement():
    res = get_evaluator("trueform").evaluate(Difference(A, B, C))
    assert _volume(res) == pytest.approx(1 - 0.125 - 0.015625, abs=1e-12)
    assert res.counters["primitives"] == 3 and _closed(res)


@needs_trueform
def test_trueform_complement_universe_and_empty_set():
    ev = get_evaluator("trueform")
    comp = ev.evaluate(Complement(A))
    assert comp.unbounded and _volume(comp) == pytest.approx(-1.0, abs=1e-12)
    universe = ev.evaluate(Union(A, Complement(A)))
    assert len(universe.F) == 0 and universe.unbounded
    empty = ev.evaluate(Intersection(A, box("far", (5, 5, 5), (6, 6, 6))))
    assert len(empty.F) == 0 and not empty.unbounded


@needs_trueform
def test_trueform_takes_a_nonmanifold_primitive():
    ev = get_evaluator("trueform")
    assert ev.capabilities.nonmanifold_input
    assert _volume(ev.evaluate(Union(_nonmanifold_two_boxes(), SLAB))) == pytest.approx(2.25)


@needs_trueform
def test_trueform_does_not_read_inside_out_as_unbounded_so_it_does_not_claim_it():
    inside_out = Primitive("a_inv", A.V, A.F[:, ::-1].copy())
    big = box("big", (-1, -1, -1), (2, 2, 2))
    ev = get_evaluator("trueform")
    res = ev.evaluate(Intersection(inside_out, big))
    assert _volume(res) != pytest.approx(26.0)    # what the unbounded reading would give
    assert not ev.capabilities.unbounded_input


def test_trueform_missing_is_unavailable_and_says_how_to_install_it(monkeypatch):
    import sys

    from csgbench.baselines.trueform import Trueform

    monkeypatch.setitem(sys.modules, "trueform", None)   # import fails as if not installed
    with pytest.raises(Unavailable, match=r"trueform: .*TRUEFORM=1"):
        Trueform().check_available()


# --------------------------------------------------------------------------------- report
def test_table5_comparison_names_each_cell_where_paper_and_here_differ():
    from csgbench.harness.report.aggregate import NOT_RUN
    from csgbench.harness.report.barki import _table5_differences

    paper = {"nef": "NO2", "ours": "YES"}
    assert _table5_differences(paper, {"cgal-nef": "NO2 0/3", "kigumi": "YES 4/4",
                                       "ncsg": "YES 1/1"}) == "same"
    text = _table5_differences(paper, {"cgal-nef": "YES 2/2", "kigumi": NOT_RUN,
                                       "ncsg": NOT_RUN})
    assert "cgal-nef YES where Nef (paper) NO2" in text and "kigumi: not tested" in text
