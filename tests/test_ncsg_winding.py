"""ncsg on self-intersecting primitives: each one denotes the set where its winding number is
at least 1 (at least 0 when inside-out), evaluated exactly (evaluator/README.md "Winding
numbers"). Volumes are compared with the same set built from clean primitives, or with
libigl-nary (winding numbers on an exact arrangement) where it is installed."""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.cases import shapes
from csgbench.cases import self_intersecting as si
from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.registry import get_evaluator
from csgbench.harness.tree import Difference, Intersection, Primitive, Union

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg")
from csgbench.evaluator.adapter import Ncsg  # noqa: E402


def _ev(tree, **kw):
    return Ncsg(**kw).evaluate(tree)


def _check(res):
    rep = inspect_mesh(res.V, res.F)
    assert rep.closed and rep.oriented, rep
    return rep.volume


def _sphere(c=(0.0, 0.0, 0.0), r=1.0, n=12):
    return shapes.uv_sphere(c, r, n, n // 2)


def _libigl_volume(tree):
    ev = get_evaluator("libigl-nary")
    try:
        ev.check_available()
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"libigl-nary unavailable: {exc}")
    res = ev.evaluate(tree)
    return inspect_mesh(res.V, res.F).volume


def test_two_overlapping_components_in_one_mesh_are_their_union():
    A, B = _sphere(), _sphere((0.5, 0.2, 0.1))
    one = Primitive("two", *si.overlapping_components([A, B]))
    res = _ev(Union(one))
    assert res.counters["self_intersecting_primitives"] == 1
    assert res.counters["self_intersecting_pairs"] > 0
    union = _ev(Union(Primitive("a", *A), Primitive("b", *B)))
    assert _check(res) == pytest.approx(_check(union), rel=1e-12)
    # and inside a tree: minus a box crossing both spheres
    box = Primitive("box", *shapes.box((-0.3, -0.3, -0.3), (1.2, 0.4, 0.4)))
    got = _check(_ev(Difference(one, box)))
    want = _check(_ev(Difference(Union(Primitive("a", *A), Primitive("b", *B)), box)))
    assert got == pytest.approx(want, rel=1e-12)


def test_three_overlapping_components_winding_three_counted_once():
    parts = [_sphere((0.3 * k, 0.1 * k, 0.0)) for k in range(3)]
    res = _ev(Union(Primitive("three", *si.overlapping_components(parts))))
    want = _ev(Union(*[Primitive(f"s{k}", *p) for k, p in enumerate(parts)]))
    assert _check(res) == pytest.approx(_check(want), rel=1e-12)


def test_mesh_overlapping_itself_winding_two_region_counted_once():
    # the squeezed torus's two long sides overlap across the hole: the signed volume counts
    # the overlap twice, the solid once
    V, F = si.squeezed_torus(1.0, 0.25, 0.4, 32, 8)
    signed = inspect_mesh(V, F).volume
    t = Union(Primitive("torus", V, F))
    got = _check(_ev(t))
    assert got < signed - 1e-3
    assert got == pytest.approx(_libigl_volume(t), rel=1e-9)


def test_fold_winding_two_along_a_doubled_tube():
    V, F = si.tube(si.double_loop(48), 0.15, 6)
    box = Primitive("box", *shapes.box((-0.2, -1.0, -0.5), (1.0, 1.0, 0.5)))
    t = Difference(Primitive("loop", V, F), box)
    assert _check(_ev(t)) == pytest.approx(_libigl_volume(t), rel=1e-9)


def test_figure_eight_tube_crossing_itself():
    V, F = si.tube(si.figure_eight(32), 0.2, 6)
    t = Intersection(Primitive("eight", V, F), Primitive("s", *_sphere((0.0, 0.0, 0.0), 0.5)))
    assert _check(_ev(t)) == pytest.approx(_libigl_volume(t), rel=1e-9)


def test_duplicated_faces_winding_two_is_the_shape_once():
    A = _sphere()
    res = _ev(Union(Primitive("dup", *si.overlapping_components([A, A]))))
    assert _check(res) == pytest.approx(inspect_mesh(*A).volume, rel=1e-12)
    assert len(res.F) == len(A[1])  # one copy of each face


def test_opposite_coincident_faces_cancel():
    # two boxes side by side in one mesh: their faces on x = 1 coincide with opposite
    # orientations, the winding number does not change there, the wall is gone
    A, B = shapes.box((0, 0, 0), (1, 1, 1)), shapes.box((1, 0, 0), (2, 1, 1))
    res = _ev(Union(Primitive("wall", *si.overlapping_components([A, B]))))
    assert _check(res) == pytest.approx(2.0, rel=1e-15)
    in_wall = np.all(res.V[res.F][:, :, 0] == 1.0, axis=1)
    assert not in_wall.any()


def test_pinched_vertex_is_accepted_as_is():
    # two tetrahedra meeting only at the origin, one mesh (a non-manifold vertex): no
    # self-intersection, the ordinary pipeline, the solid unchanged
    T = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    TF = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    V = np.vstack([T, -T[1:]])
    F2 = np.where(TF == 0, 0, TF + 3)[:, ::-1]  # mirrored: faces reversed to stay outward
    F = np.vstack([TF, F2])
    res = _ev(Union(Primitive("pinched", V, F)))
    assert res.counters["self_intersecting_primitives"] == 0
    assert _check(res) == pytest.approx(1 / 3, rel=1e-15)


def test_inside_out_self_intersecting_mesh_is_the_complement():
    # reversed faces: winding numbers 0, -1, -2; the set is where it is >= 0, the outside
    # of the two spheres (as an inverted clean mesh is the complement of its inside)
    V, F = si.overlapping_components([_sphere(), _sphere((0.5, 0.0, 0.0))])
    box = Primitive("box", *shapes.box((-2, -2, -2), (3, 3, 3)))
    got = _check(_ev(Intersection(box, Primitive("inv", V, F[:, ::-1].copy()))))
    want = _check(_ev(Difference(box, Primitive("two", V, F))))
    assert got == pytest.approx(want, rel=1e-12)


def test_strict_refuses_self_intersecting_input():
    V, F = si.overlapping_components([_sphere(), _sphere((0.5, 0.0, 0.0))])
    with pytest.raises(ValueError, match=r"primitive 0 'two': self-intersecting \(faces"):
        _ev(Union(Primitive("two", V, F)), strict=True)
    strict = get_evaluator("ncsg-strict")
    assert strict.name == "ncsg-strict" and strict.strict
    assert not strict.capabilities.self_intersecting_input
    assert get_evaluator("ncsg").capabilities.self_intersecting_input


def test_open_mesh_is_still_invalid_input_with_its_boundary_edges():
    V, F = si.overlapping_components([_sphere(), _sphere((0.5, 0.0, 0.0))])
    for strict in (False, True):
        with pytest.raises(ValueError, match=r"primitive 0 'open': not closed, \d+ boundary edges"):
            _ev(Union(Primitive("open", V, F[1:])), strict=strict)


def test_clean_input_takes_the_ordinary_pipeline():
    res = _ev(Union(Primitive("a", *_sphere()), Primitive("b", *_sphere((0.5, 0.1, 0.2)))))
    assert res.counters["general_path"] == 0
    assert res.counters["self_intersecting_primitives"] == 0
    assert res.counters["self_intersecting_pairs"] == 0
    assert "general" not in res.phases


def test_self_intersecting_leaves_in_a_tree_agree_with_libigl_nary():
    a = Primitive("torus", *si.squeezed_torus(1.0, 0.2, 0.35, 24, 6))
    b = Primitive("two", *si.overlapping_components([_sphere((0.6, 0, 0), 0.5),
                                                      _sphere((0.9, 0.2, 0), 0.5)]))
    c = Primitive("c", *shapes.cylinder((0, 0, -1), (0, 0, 1), 0.3, 12, 1))
    t = Difference(Union(a, b), c)
    assert _check(_ev(t)) == pytest.approx(_libigl_volume(t), rel=1e-9)


def test_one_and_two_threads_give_the_same_output():
    t = Union(Primitive("two", *si.overlapping_components([_sphere(), _sphere((0.5, 0.2, 0.1))])))
    m = _ncsg
    from csgbench.evaluator.adapter import flatten
    f = flatten(t)
    r1 = m.evaluate(f.V, f.F, f.names, f.ops, threads=1)
    r2 = m.evaluate(f.V, f.F, f.names, f.ops, threads=2)
    assert np.array_equal(r1["V"], r2["V"]) and np.array_equal(r1["F"], r2["F"])


@pytest.mark.parametrize("seed", [102, 103, 105])
def test_identity_family_draws_closed_self_intersecting_operands(seed):
    from csgbench.cases.operands import FAMILIES, generate
    assert FAMILIES["self_intersecting"].needs_capability == "self_intersecting_input"
    ops = generate("self_intersecting", seed)
    assert ops.skipped is None and set(ops.operands) == {"P", "Q", "R"}
    n_self = 0
    for op in ops.operands.values():
        rep = inspect_mesh(op.V, op.F)
        assert rep.closed and rep.oriented and rep.volume > 0
        n_self += _ev(Union(Primitive(op.name, op.V, op.F))).counters["self_intersecting_primitives"]
    assert n_self >= 2  # P and Q always are; R with probability 2/3


# ---------------------------------------------------------------- equivalent operands
def _self_intersecting_operands():
    A, B = _sphere(), _sphere((0.5, 0.2, 0.1))
    yield "two_spheres", si.overlapping_components([A, B])
    yield "squeezed_torus", si.squeezed_torus(1.0, 0.25, 0.4, 32, 8)


@pytest.mark.parametrize("name,mesh", list(_self_intersecting_operands()))
@pytest.mark.parametrize("op", [Intersection, Union])
def test_self_intersecting_primitive_and_its_reordered_copy_merge(name, mesh, op):
    # the copy has the same oriented triangles in another order (Barki's Table 2): merged
    # before any intersection work, so P op P_copy is evaluated as P alone
    from csgbench.harness.exact_match import same_triangles
    V, F = mesh
    alone = _ev(Union(Primitive("P", V, F)))
    t = op(Primitive("P", V, F), Primitive("P_copy", *shapes.reordered(V, F)))
    res = _ev(t)
    assert res.counters["equivalent_operands"] == 1
    assert res.counters["primitives"] == 1
    # the validation's findings are the input's: both operands self-intersect
    assert res.counters["self_intersecting_primitives"] == 2
    assert res.counters["self_intersecting_pairs"] == 2 * alone.counters["self_intersecting_pairs"]
    assert same_triangles(res.V, res.F, alone.V, alone.F)[0]
    assert _check(res) == pytest.approx(_libigl_volume(t), rel=1e-9)


def test_self_intersecting_primitive_minus_its_reordered_copy_is_empty():
    V, F = si.overlapping_components([_sphere(), _sphere((0.5, 0.2, 0.1))])
    res = _ev(Difference(Primitive("P", V, F), Primitive("P_copy", *shapes.reordered(V, F))))
    assert res.counters["equivalent_operands"] == 1
    assert len(res.F) == 0


@pytest.mark.parametrize("name,mesh", list(_self_intersecting_operands()))
def test_self_intersecting_primitive_and_its_reversed_copy_are_complementary(name, mesh):
    # the copy turned over has the winding numbers negated and the other inside-out flag:
    # where P's is >= 1, the copy's set is where it is <= 0, P's complement
    from csgbench.harness.exact_match import same_triangles
    V, F = mesh
    Vr, Fr = shapes.reordered(V, F)
    P, R = Primitive("P", V, F), Primitive("P_reversed", Vr, shapes.flip(Fr))
    alone = _ev(Union(P))
    everything = _ev(Union(P, R))
    assert everything.counters["complementary_operands"] == 1
    assert everything.unbounded and len(everything.F) == 0
    empty = _ev(Intersection(P, R))
    assert not empty.unbounded and len(empty.F) == 0
    minus = _ev(Difference(P, R))            # P minus its complement: P
    assert minus.counters["complementary_operands"] == 1 and minus.counters["primitives"] == 1
    assert same_triangles(minus.V, minus.F, alone.V, alone.F)[0]


def _flip_one_diagonal(V, F):
    """F with the diagonal of its first flat square turned: triangles (u, v, w1) and
    (v, u, w2) in one plane become (u, w2, w1) and (w2, v, w1). (For coordinates whose
    products are exact, as the boxes' here, the plane test is exact.)"""
    F = F.copy()
    for i, (u, v, w1) in enumerate(F):
        for k, g in enumerate(F):
            for r in range(3):
                if k != i and g[r] == v and g[(r + 1) % 3] == u:
                    w2 = g[(r + 2) % 3]
                    if np.linalg.det(np.array([V[v] - V[u], V[w1] - V[u], V[w2] - V[u]])) == 0:
                        F[i], F[k] = (u, w2, w1), (w2, v, w1)
                        return F
    raise AssertionError("no flat square")


def test_self_intersecting_primitive_is_not_merged_with_another_triangulation():
    # coverage by areas proves nothing on a self-intersecting surface: two overlapping boxes
    # in one mesh and the same with one square face split along its other diagonal (the same
    # surface) are not merged; the general path resolves their coincident faces
    A, B = shapes.box((0, 0, 0), (1, 1, 1)), shapes.box((0.5, 0.25, 0.125), (1.5, 1.25, 1.125))
    V, F = si.overlapping_components([A, B])
    G = _flip_one_diagonal(V, F)
    assert inspect_mesh(V, G).closed and not np.array_equal(np.sort(F, 1), np.sort(G, 1))
    P = Primitive("P", V, F)
    res = _ev(Intersection(P, Primitive("P_other", V, G)))
    assert res.counters["equivalent_operands"] == 0
    assert res.counters["primitives"] == 2
    assert _check(res) == pytest.approx(_check(_ev(Union(P))), rel=1e-12)
