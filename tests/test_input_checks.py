"""The input checks (csgbench.harness.input_checks): each defect named with its check, and what is a
defect depending on the evaluator's capabilities."""
import numpy as np
import pytest

from csgbench.harness.evaluator import Capabilities
from csgbench.harness.input_checks import CHECKS, check_primitive, check_tree
from csgbench.harness.tree import Primitive, Union

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
PLAIN = Capabilities()
WINDING = Capabilities(self_intersecting_input=True, nonmanifold_input=True)


def _check(V, F, caps=PLAIN):
    d = check_primitive(2, "x.obj", V, F, caps)
    return None if d is None else (d.check, d.message)


def test_a_clean_cube_passes_every_check():
    assert _check(CUBE_V, CUBE_F) is None


@pytest.mark.parametrize("make, check, words", [
    (lambda: (CUBE_V[:, :2], CUBE_F), "shape", "#V by 3"),
    (lambda: (np.where(np.arange(24).reshape(8, 3) == 4, np.inf, CUBE_V), CUBE_F), "finite",
     "non-finite"),
    (lambda: (CUBE_V, CUBE_F[:0]), "no_faces", "no faces (8 vertices only)"),
    (lambda: (CUBE_V, np.where(CUBE_F == 7, 98, CUBE_F)), "indices", "out of range 0..7"),
    (lambda: (CUBE_V, np.where(CUBE_F == 7, -1, CUBE_F)), "indices", "out of range"),
    (lambda: (CUBE_V, np.vstack([CUBE_F, [[0, 0, 1]]])), "repeated_vertex", "face 12 [0, 0, 1]"),
    (lambda: (CUBE_V * 1e300, CUBE_F), "coordinate_range", "largest |coordinate| 1e+300"),
    (lambda: (CUBE_V * 1e-300, CUBE_F), "coordinate_range", "extent 1e-300"),
    (lambda: (CUBE_V, CUBE_F[1:]), "closed", "3 boundary edges"),
    (lambda: (CUBE_V, np.vstack([CUBE_F[:1, ::-1], CUBE_F[1:]])), "oriented", "inconsistently"),
    (lambda: (CUBE_V, np.vstack([CUBE_F, CUBE_F])), "duplicate_faces", "12 duplicated faces"),
    (lambda: (CUBE_V, np.vstack([CUBE_F, CUBE_F[:2], CUBE_F[:2, ::-1]])), "duplicate_faces",
     "opposite faces"),
    (lambda: (CUBE_V, CUBE_F[:, ::-1]), "inside_out", "signed volume -1"),
])
def test_each_defect_is_named_with_its_check(make, check, words):
    got = _check(*make())
    assert got is not None and got[0] == check, got
    assert got[1].startswith("primitive 2 'x.obj': ") and words in got[1], got
    assert check in CHECKS


def test_capabilities_decide_what_is_a_defect():
    doubled = (CUBE_V, np.vstack([CUBE_F, CUBE_F]))
    assert _check(*doubled)[0] == "duplicate_faces"
    # a winding-number evaluator takes the doubly covered cube (winding number 2 inside),
    # which is not even manifold: every edge has four faces
    assert _check(*doubled, caps=WINDING) is None
    assert _check(*doubled, caps=Capabilities(self_intersecting_input=True)) is None
    assert _check(*doubled, caps=Capabilities(nonmanifold_input=True))[0] == "duplicate_faces"
    assert _check(CUBE_V, CUBE_F[:, ::-1], caps=Capabilities(unbounded_input=True)) is None


def test_the_exact_self_intersection_test_is_the_engines_and_its_absence_is_said():
    tree = Union(Primitive("a", CUBE_V, CUBE_F), Primitive("b", CUBE_V + 0.5, CUBE_F))
    d, skipped = check_tree(tree, PLAIN)
    assert d is None and skipped == ["self_intersection"]
    d, skipped = check_tree(tree, PLAIN, exact_test=lambda n, V, F: "self-intersecting (x)"
                            if n == "b" else None)
    assert skipped == [] and d.check == "self_intersection"
    assert d.message == "primitive 1 'b': self-intersecting (x)"
    # not asked of an evaluator that defines solids by winding numbers
    d, skipped = check_tree(tree, WINDING, exact_test=lambda *a: "self-intersecting")
    assert d is None and skipped == []


def test_ncsg_exact_test_finds_a_self_intersecting_primitive():
    adapter = pytest.importorskip("csgbench.evaluator.adapter")
    try:
        adapter._module()
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"ncsg not built: {exc}")
    # two cubes overlapping in one primitive: closed, oriented, manifold, self-intersecting
    V = np.vstack([CUBE_V, CUBE_V + 0.5])
    F = np.vstack([CUBE_F, CUBE_F + 8])
    assert _check(V, F) is None
    what = adapter.self_intersection_defect("two.obj", V, F)
    assert what is not None and "self-intersecting" in what
    assert adapter.self_intersection_defect("cube.obj", CUBE_V, CUBE_F) is None
