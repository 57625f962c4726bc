"""The CGAL baselines (cgal-nef, cgal-corefine) on tiny scenes built inline.

Box-only scenes have exact volumes (every output vertex is a double); curved scenes are
checked by the two CGAL evaluators agreeing. The tests that need the extension
``csgbench.baselines._cgal`` are skipped when it is not built; the flattener is tested regardless.
"""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.baselines import _cgal_program as prog
from csgbench.harness.evaluator import EvaluationError, Unsupported
from csgbench.harness.mesh import inspect_mesh, signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union, bind, parse_tree

try:
    from csgbench.baselines import _cgal
except ImportError:  # not built
    _cgal = None

needs_cgal = pytest.mark.skipif(_cgal is None, reason="csgbench.baselines._cgal is not built")

# ----------------------------------------------------------------------------- scenes
# Box corners: vertex 4*ix + 2*iy + iz; triangles counter-clockwise seen from outside.
_BOX_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def box_mesh(lo, hi):
    V = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                  for z in (lo[2], hi[2])], dtype=np.float64)
    return V, _BOX_F.copy()


def box(name, lo, hi):
    return Primitive(name, *box_mesh(lo, hi))


def uv_sphere(name, center, r, nu=16, nv=8):
    V = [[0.0, 0.0, r]]
    for j in range(1, nv):
        th = np.pi * j / nv
        for i in range(nu):
            ph = 2 * np.pi * i / nu
            V.append([r * np.sin(th) * np.cos(ph), r * np.sin(th) * np.sin(ph), r * np.cos(th)])
    V.append([0.0, 0.0, -r])
    V = np.array(V) + np.asarray(center, dtype=np.float64)
    south = len(V) - 1

    def ring(j, i):
        return 1 + (j - 1) * nu + (i % nu)

    F = [[0, ring(1, i), ring(1, i + 1)] for i in range(nu)]
    for j in range(1, nv - 1):
        for i in range(nu):
            a, b, c, d = ring(j, i), ring(j, i + 1), ring(j + 1, i), ring(j + 1, i + 1)
            F += [[a, c, d], [a, d, b]]
    F += [[south, ring(nv - 1, i + 1), ring(nv - 1, i)] for i in range(nu)]
    return Primitive(name, V, np.array(F))


def box_volume(lo, hi):
    return float(np.prod(np.clip(np.asarray(hi, float) - np.asarray(lo, float), 0, None)))


def meet(*boxes):
    lo = np.max([b[0] for b in boxes], axis=0)
    hi = np.min([b[1] for b in boxes], axis=0)
    return lo, hi


A_BOX = ([0, 0, 0], [2, 2, 2])
B_BOX = ([1, 1, 1], [3, 3, 3])
C_BOX = ([1.5, -1, 0.5], [4, 4, 1.75])
D_BOX = ([-1, 0.5, -1], [2.5, 1.25, 4])


@pytest.fixture
def boxes():
    return {k: box(k, *b) for k, b in dict(A=A_BOX, B=B_BOX, C=C_BOX, D=D_BOX).items()}


def nef():
    from csgbench.baselines.cgal_nef import CgalNef
    ev = CgalNef()
    ev.check_available()
    return ev


def corefine():
    from csgbench.baselines.cgal_corefine import CgalCorefine
    ev = CgalCorefine()
    ev.check_available()
    return ev


def both():
    return [nef(), corefine()]


def assert_closed_oriented(res):
    rep = inspect_mesh(res.V, res.F)
    assert rep.closed and rep.oriented, rep
    assert rep.degenerate_faces == 0, rep
    return rep


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


# ----------------------------------------------------------------------------- flattener
def test_flatten_postfix_and_shared_primitives(boxes):
    A, B, C, D = (boxes[k] for k in "ABCD")
    tree = Difference(Union(A, B), Intersection(C, D), Complement(A))
    p = prog.flatten(tree)
    assert p.names == ["A", "B", "C", "D"]  # A twice in the tree, stored once
    assert p.ops == [(prog.OP_PUSH, 0), (prog.OP_PUSH, 1), (prog.OP_UNION, 2),
                     (prog.OP_PUSH, 2), (prog.OP_PUSH, 3), (prog.OP_INTERSECTION, 2),
                     (prog.OP_PUSH, 0), (prog.OP_COMPLEMENT, 0), (prog.OP_DIFFERENCE, 3)]
    V, F = p.arrays()[0]
    assert V.dtype == np.float64 and F.dtype == np.int64
    assert V.flags.c_contiguous and F.flags.c_contiguous


def test_flatten_one_operand_node_and_bound_names(boxes):
    p = prog.flatten(Union(boxes["A"]))
    assert p.ops == [(prog.OP_PUSH, 0)]
    # bind() gives a name one object: a name used twice is one primitive
    t = bind(parse_tree("A + A"), {"A": box_mesh(*A_BOX)})
    assert prog.flatten(t).ops == [(prog.OP_PUSH, 0), (prog.OP_PUSH, 0), (prog.OP_UNION, 2)]


def test_flatten_unbound_primitive_is_an_error():
    with pytest.raises(EvaluationError, match="primitive 0 'A'"):
        prog.flatten(parse_tree("A + B"))


def test_message_names_primitive():
    msg = prog.name_primitive_in_message("primitive 1: not closed", ["a", "b"])
    assert msg == "primitive 1 'b': not closed"
    assert prog.name_primitive_in_message("program: bad", ["a"]) == "program: bad"


@needs_cgal
def test_opcodes_match_module():
    for name in ("OP_PUSH", "OP_UNION", "OP_INTERSECTION", "OP_DIFFERENCE", "OP_COMPLEMENT"):
        assert getattr(_cgal, name) == getattr(prog, name)
    assert _cgal.cgal_version().count(".") >= 1


# ----------------------------------------------------------------------------- registry
@needs_cgal
@pytest.mark.parametrize("name", ["cgal-nef", "cgal-corefine"])
def test_registry_describes_available(name):
    from csgbench.harness.registry import describe
    info = describe(name)
    assert info.available, info.reason
    assert info.version == _cgal.cgal_version()
    assert info.capabilities["exact"] is True
    assert info.capabilities["complement"] is (name == "cgal-nef")


# ----------------------------------------------------------------------------- box scenes
@needs_cgal
@pytest.mark.parametrize("op,expected", [(Union, 15.0), (Intersection, 1.0), (Difference, 7.0)])
def test_two_overlapping_boxes_exact(boxes, op, expected):
    for ev in both():
        res = ev.evaluate(op(boxes["A"], boxes["B"]))
        rep = assert_closed_oriented(res)
        assert rep.manifold
        assert not res.unbounded
        assert rel(rep.volume, expected) <= 1e-12, (ev.name, rep.volume)
        assert res.threads == 1
        # C++-measured conversion time goes to the harness
        assert res.convert_s >= 0.0 and "convert_s_inside" not in res.counters
        assert set(res.phases) >= {"check_s", "boolean_s", "convert_out_s"}


@needs_cgal
def test_four_box_expression_exact(boxes):
    """(A + B) - C * D, volume by inclusion-exclusion on boxes."""
    E = meet(C_BOX, D_BOX)
    expected = (box_volume(*A_BOX) + box_volume(*B_BOX) - box_volume(*meet(A_BOX, B_BOX))
                - box_volume(*meet(A_BOX, E)) - box_volume(*meet(B_BOX, E))
                + box_volume(*meet(A_BOX, B_BOX, E)))
    tree = bind(parse_tree("(A + B) - C * D"), {k: (p.V, p.F) for k, p in boxes.items()})
    vols = []
    for ev in both():
        res = ev.evaluate(tree)
        rep = assert_closed_oriented(res)
        assert rel(rep.volume, expected) <= 1e-12, (ev.name, rep.volume, expected)
        vols.append(rep.volume)
    assert rel(vols[0], vols[1]) <= 1e-9


@needs_cgal
def test_touching_boxes_are_regularized():
    A = box("A", [0, 0, 0], [1, 1, 1])
    B = box("B", [1, 0, 0], [2, 1, 1])  # shares the face x = 1 with A
    for ev in both():
        u = ev.evaluate(Union(A, B))
        rep = assert_closed_oriented(u)
        assert rel(rep.volume, 2.0) <= 1e-12 and rep.manifold
        d = ev.evaluate(Difference(A, B))
        assert rel(assert_closed_oriented(d).volume, 1.0) <= 1e-12
    i = nef().evaluate(Intersection(A, B))  # only a shared face: empty once regularized
    assert len(i.F) == 0 and not i.unbounded


@needs_cgal
def test_edge_touching_union_is_nonmanifold():
    """Boxes sharing only an edge: Nef returns the closed, non-manifold union; corefinement
    refuses to build a non-manifold result."""
    A = box("A", [0, 0, 0], [1, 1, 1])
    B = box("B", [1, 1, 0], [2, 2, 1])
    res = nef().evaluate(Union(A, B))
    rep = assert_closed_oriented(res)
    assert rep.nonmanifold_edges == 1 and rel(rep.volume, 2.0) <= 1e-12
    assert res.counters["output_2manifold"] == 0
    with pytest.raises(EvaluationError, match="^cgal-corefine: the union would not be a 2-manifold"):
        corefine().evaluate(Union(A, B))


# ----------------------------------------------------------------------------- curved scenes
@needs_cgal
def test_box_minus_sphere_nef_and_corefine_agree():
    A = box("box", [-1, -1, -1], [1, 1, 1])
    S = uv_sphere("s", [0.6, 0.4, 0.3], 0.9)
    vols = []
    for ev in both():
        res = ev.evaluate(Difference(A, S))
        rep = assert_closed_oriented(res)
        assert 0 < rep.volume < 8.0
        vols.append(rep.volume)
    assert rel(vols[0], vols[1]) <= 1e-9


@needs_cgal
def test_union_of_three_spheres_agree():
    S = [uv_sphere(f"s{i}", c, 1.0, nu=20, nv=10)
         for i, c in enumerate([[0, 0, 0], [1.1, 0.1, 0], [0.5, 0.9, 0.2]])]
    one = signed_volume(S[0].V, S[0].F)
    vols = []
    for ev in both():
        res = ev.evaluate(Union(*S))
        rep = assert_closed_oriented(res)
        assert rep.manifold
        assert one < rep.volume < 3 * one
        vols.append(rep.volume)
    assert rel(vols[0], vols[1]) <= 1e-9


# ----------------------------------------------------------------------------- complements
@needs_cgal
def test_nef_complement_is_unbounded_with_flipped_surface(boxes):
    A = boxes["A"]
    res = nef().evaluate(Complement(A))
    rep = assert_closed_oriented(res)
    assert res.unbounded
    assert rel(rep.volume, -8.0) <= 1e-12
    assert np.array_equal(np.unique(res.V, axis=0), np.unique(A.V, axis=0))


@needs_cgal
def test_nef_intersection_with_complement_is_difference(boxes):
    A, B = boxes["A"], boxes["B"]
    ev = nef()
    r1 = ev.evaluate(Intersection(A, Complement(B)))
    r2 = ev.evaluate(Difference(A, B))
    assert not r1.unbounded and not r2.unbounded
    assert rel(signed_volume(r1.V, r1.F), 7.0) <= 1e-12
    assert signed_volume(r1.V, r1.F) == signed_volume(r2.V, r2.F)
    assert np.array_equal(np.unique(r1.V, axis=0), np.unique(r2.V, axis=0))


@needs_cgal
def test_nef_all_space_and_empty(boxes):
    A, B = boxes["A"], boxes["B"]
    C = box("C", [5, 5, 5], [6, 6, 6])
    ev = nef()
    space = ev.evaluate(Union(A, Complement(A)))
    assert len(space.F) == 0 and space.unbounded
    empty = ev.evaluate(Intersection(A, Complement(A)))
    assert len(empty.F) == 0 and not empty.unbounded
    # ~A + ~C with A, C disjoint is all of space, and so is a union containing it
    assert ev.evaluate(Union(Complement(A), Complement(C))).unbounded
    r = ev.evaluate(Union(Complement(B), Union(Complement(C), C)))
    assert len(r.F) == 0 and r.unbounded
    # complement of all space is empty
    r = ev.evaluate(Complement(Union(A, Complement(A))))
    assert len(r.F) == 0 and not r.unbounded


@needs_cgal
def test_nef_unbounded_result_with_hole(boxes):
    """~A - B: the complement of A + B, unbounded, bounded by the union's surface flipped."""
    A, B = boxes["A"], boxes["B"]
    res = nef().evaluate(Difference(Complement(A), B))
    rep = assert_closed_oriented(res)
    assert res.unbounded
    assert rel(rep.volume, -15.0) <= 1e-12


@needs_cgal
def test_nef_identical_operands_union(boxes):
    A = boxes["A"]
    for tree in (Union(A, A), bind(parse_tree("A + A"), {"A": (A.V, A.F)}),
                 Union(A, box("A2", *A_BOX))):  # same solid, distinct primitives
        res = nef().evaluate(tree)
        rep = assert_closed_oriented(res)
        assert rep.manifold and rel(rep.volume, 8.0) <= 1e-12
        assert len(np.unique(res.V, axis=0)) == 8


@needs_cgal
def test_nef_primitive_with_cavity():
    V1, F1 = box_mesh([0, 0, 0], [3, 3, 3])
    V2, F2 = box_mesh([1, 1, 1], [2, 2, 2])
    P = Primitive("hollow", np.vstack([V1, V2]), np.vstack([F1, F2[:, ::-1] + 8]))
    assert signed_volume(P.V, P.F) == 26.0
    for ev in both():
        res = ev.evaluate(Union(P))
        assert rel(assert_closed_oriented(res).volume, 26.0) <= 1e-12, ev.name
        res = ev.evaluate(Union(P, box("in", [1.5, 1.5, 1.5], [1.75, 1.75, 1.75])))
        assert rel(assert_closed_oriented(res).volume, 26.0 + 0.25 ** 3) <= 1e-12, ev.name


@needs_cgal
def test_corefine_complements_rewritten_or_unsupported(boxes):
    A, B = boxes["A"], boxes["B"]
    ev = corefine()
    res = ev.evaluate(Intersection(A, Complement(B)))
    assert rel(assert_closed_oriented(res).volume, 7.0) <= 1e-12
    with pytest.raises(Unsupported, match="cgal-corefine"):
        ev.prepare(Complement(A))


@needs_cgal
def test_corefine_module_refuses_complement_opcode(boxes):
    p = prog.flatten(Complement(boxes["A"]))
    with pytest.raises(ValueError, match="does not support complements"):
        _cgal.corefine_evaluate(p.arrays(), p.ops)


# ----------------------------------------------------------------------------- bad input
@needs_cgal
def test_open_box_is_refused_naming_primitive_0(boxes):
    V, F = box_mesh(*A_BOX)
    open_box = Primitive("open", V, F[:-1])
    for ev in both():
        with pytest.raises(EvaluationError) as ei:
            ev.evaluate(Union(open_box, boxes["B"]))
        msg = str(ei.value)
        assert "primitive 0 'open'" in msg and "not a closed 2-manifold" in msg, msg
        assert "boundary edges" in msg
    with pytest.raises(EvaluationError, match="cannot build a Nef polyhedron"):
        nef().evaluate(Union(open_box, boxes["B"]))


@needs_cgal
@pytest.mark.parametrize("defect,match", [
    ("inside_out", "inside-out"),
    ("cavity_outward", "does not bound a volume"),
    ("self_intersecting", "self-intersecting"),
    ("index", "out of range"),
    ("nonmanifold_edge", "more than two faces"),
    ("flipped_face", "inconsistently oriented"),
    ("degenerate", "degenerate"),
])
def test_defective_primitive_messages(boxes, defect, match):
    V, F = box_mesh(*A_BOX)
    if defect == "inside_out":
        F = F[:, ::-1]
    elif defect == "cavity_outward":  # an inner shell facing outward: nesting inconsistent
        V2, F2 = box_mesh([0.5, 0.5, 0.5], [1.5, 1.5, 1.5])
        V, F = np.vstack([V, V2]), np.vstack([F, F2 + 8])
    elif defect == "self_intersecting":
        V2, F2 = box_mesh([1, 1, 1], [3, 3, 3])
        V, F = np.vstack([V, V2]), np.vstack([F, F2 + 8])
    elif defect == "index":
        F = F.copy()
        F[3, 1] = 99
    elif defect == "nonmanifold_edge":
        # a second box touching the first along the edge x = y = 2, welded onto its vertices
        V2, F2 = box_mesh([2, 2, 0], [4, 4, 2])
        F2 = F2 + 8
        F2 = np.where(F2 == 8, 6, np.where(F2 == 9, 7, F2))  # (2,2,0) -> 6, (2,2,2) -> 7
        V, F = np.vstack([V, V2]), np.vstack([F, F2])
    elif defect == "flipped_face":
        F = F.copy()
        F[0] = F[0, ::-1]
    elif defect == "degenerate":
        # split edge 0-1 by vertex 8 on the x = 0 side only, and close the slit with the
        # flat triangle (1, 8, 0): closed, oriented, manifold, one zero-area face
        V = np.vstack([V, [[0.0, 0.0, 1.0]]])
        F = np.vstack([[[0, 8, 3], [8, 1, 3]], F[1:], [[1, 8, 0]]])
    P = Primitive("bad", V, F)
    for ev in both():
        with pytest.raises(EvaluationError, match=match) as ei:
            ev.evaluate(Union(boxes["B"], P))
        assert "primitive 1 'bad'" in str(ei.value)


@needs_cgal
def test_module_rejects_bad_arguments_with_exceptions(boxes):
    V, F = box_mesh(*A_BOX)
    for fn in (_cgal.nef_evaluate, _cgal.corefine_evaluate):
        with pytest.raises(ValueError, match="primitive 0: F must be"):
            fn([(V, F.astype(np.float64) + 0.5)], [(0, 0)])
        with pytest.raises(ValueError, match="primitive 0: expected a"):
            fn([V], [(0, 0)])
        with pytest.raises(ValueError, match="stack underflow"):
            fn([(V, F)], [(0, 0), (1, 2)])
        with pytest.raises(ValueError, match="push of primitive 3"):
            fn([(V, F)], [(0, 3)])
        with pytest.raises(ValueError, match="leaves 2 entries"):
            fn([(V, F)], [(0, 0), (0, 0)])
        with pytest.raises(ValueError, match="unknown opcode 9"):
            fn([(V, F)], [(0, 0), (9, 1)])
        with pytest.raises(ValueError, match="primitive 0: no faces"):
            fn([(V, F[:0])], [(0, 0)])
        with pytest.raises(ValueError, match="non-finite"):
            fn([(np.where(V == 2, np.nan, V), F)], [(0, 0)])


@needs_cgal
def test_both_round_the_same_exact_vertices_identically():
    """Intersection vertices are rounded once, to nearest: the two evaluators' vertex sets
    of a curved result are bit-identical."""
    S1 = uv_sphere("a", [0, 0, 0], 1.0, nu=24, nv=12)
    S2 = uv_sphere("b", [0.31, 0.17, 0.23], 0.93, nu=24, nv=12)
    rn, rc = (ev.evaluate(Difference(S1, S2)) for ev in both())
    assert rn.counters["exact_roundings"] > 0
    assert np.array_equal(np.unique(rn.V, axis=0), np.unique(rc.V, axis=0))


# ----------------------------------------------------------------------------- unavailable
@pytest.mark.parametrize("headers,match", [
    (False, "CGAL headers not found; install libcgal-dev"),
    (True, "not built or does not load; run `make build`"),
])
def test_unavailable_when_module_missing(monkeypatch, headers, match):
    import sys
    from csgbench.baselines.cgal_corefine import CgalCorefine
    from csgbench.baselines.cgal_nef import CgalNef
    from csgbench.harness.evaluator import Unavailable
    monkeypatch.setitem(sys.modules, "csgbench.baselines._cgal", None)  # import fails
    monkeypatch.setattr(prog, "_cgal_headers_found", lambda: headers)
    for cls in (CgalNef, CgalCorefine):
        with pytest.raises(Unavailable, match=match):
            cls().check_available()
        assert cls().version() == "unknown"
