"""Generality of ncsg: the configurations of Barki et al. 2015 (§6-7, Table 5).

Equivalent and complementary operands (also triangulated differently, also as separate
primitives that the adapter does not deduplicate), disjoint / nested / multi-shell
operands, T-junction and zero-area repair, and every harness case at small size.
References: CGAL Nef polyhedra (exact) when built, analytic volumes for boxes.
"""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from csgbench.harness.hausdorff import hausdorff
from csgbench.harness.mesh import inspect_mesh, signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built")

from csgbench.cases.registry import Skip  # noqa: E402
from csgbench.cases.registry import build_case as _build_case  # noqa: E402


def build_case(spec: str):
    """The case, or a skip with the reason when its model is not in the models folder."""
    try:
        return _build_case(spec)
    except Skip as exc:
        pytest.skip(str(exc))
from csgbench.evaluator.adapter import OP_COMPLEMENT, OP_DIFFERENCE, OP_INTERSECTION, OP_PUSH, OP_UNION, Ncsg  # noqa: E402

REL = 1e-9


@pytest.fixture(scope="module")
def ev():
    e = Ncsg()
    e.check_available()
    return e


@pytest.fixture(scope="module")
def nef():
    if importlib.util.find_spec("csgbench.baselines._cgal") is None:
        pytest.skip("csgbench.baselines._cgal is not built")
    from csgbench.harness.evaluator import Unavailable
    from csgbench.harness.registry import get_evaluator
    try:
        n = get_evaluator("cgal-nef")
        n.check_available()
    except Unavailable as exc:
        pytest.skip(str(exc))
    return n


# ---------------------------------------------------------------- shapes
def box(lo=(-1, -1, -1), hi=(1, 1, 1), diag=0):
    """Axis-aligned box; diag picks the diagonals of the face triangulations."""
    V = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])],
                 dtype=np.float64)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    F = []
    for a, b, c, d in quads:
        if diag == 0:
            F += [(a, b, c), (a, c, d)]
        else:
            F += [(a, b, d), (b, c, d)]
    return V, np.array(F, dtype=np.int64)


def box_fan(lo=(-1, -1, -1), hi=(1, 1, 1)):
    """The same box with every face split into 4 triangles around its centre."""
    V0, _ = box(lo, hi)
    V = [tuple(v) for v in V0]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    F = []
    for q in quads:
        c = len(V)
        V.append(tuple(np.mean([V0[i] for i in q], axis=0)))
        for i in range(4):
            F.append((q[i], q[(i + 1) % 4], c))
    return np.array(V, dtype=np.float64), np.array(F, dtype=np.int64)


def box_split_edge(lo=(-1, -1, -1), hi=(1, 1, 1)):
    """The same box with a vertex at the middle of the edge (lo, lo, lo)-(hi, lo, lo), the two
    faces on that edge triangulated around it (their patch boundaries have one more edge)."""
    V, F = box(lo, hi)
    m = len(V)
    V = np.vstack([V, [(lo[0] + hi[0]) / 2, lo[1], lo[2]]])
    split = {(0, 4, 5, 1): [(0, m, 1), (m, 4, 5), (m, 5, 1)],
             (0, 2, 6, 4): [(m, 0, 2), (m, 2, 6), (m, 6, 4)]}
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    F = []
    for a, b, c, d in quads:
        F += split.get((a, b, c, d), [(a, b, c), (a, c, d)])
    return V, np.array(F, dtype=np.int64)


def uv_sphere(n=16, m=10, r=1.0, c=(0, 0, 0)):
    th = np.pi * np.arange(1, m) / m
    ph = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                     np.repeat(np.cos(th)[:, None], n, axis=1)], -1).reshape(-1, 3)
    V = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    F = []
    j = np.arange(n)
    jn = (j + 1) % n
    F.append(np.stack([np.zeros(n, int), 1 + j, 1 + jn], 1))
    for i in range(m - 2):
        a, b = 1 + i * n, 1 + (i + 1) * n
        F.append(np.stack([a + j, b + j, b + jn], 1))
        F.append(np.stack([a + j, b + jn, a + jn], 1))
    last, bot = 1 + (m - 2) * n, len(V) - 1
    F.append(np.stack([np.full(n, bot), last + jn, last + j], 1))
    return np.ascontiguousarray(V * r + np.asarray(c, float)), np.vstack(F).astype(np.int64)


def flipped(VF):
    V, F = VF
    return V.copy(), np.ascontiguousarray(F[:, ::-1])


def raw(meshes, ops):
    """Call the C++ core directly: every mesh is its own primitive (no deduplication)."""
    Vs = [np.ascontiguousarray(V, np.float64) for V, _ in meshes]
    Fs = [np.ascontiguousarray(F, np.int64) for _, F in meshes]
    names = [f"P{i}" for i in range(len(meshes))]
    return _ncsg.evaluate(Vs, Fs, names, np.array(ops, dtype=np.int64).reshape(-1, 2),
                          validate=True, threads=2)


def closed_oriented(V, F):
    rep = inspect_mesh(V, F)
    assert rep.closed and rep.oriented and rep.degenerate_faces == 0, rep
    return rep


def same_set(V, F, V0, F0):
    rep = closed_oriented(V, F)
    want = signed_volume(V0, F0)
    assert abs(rep.volume - want) <= REL * abs(want), (rep.volume, want)
    assert hausdorff(V, F, V0, F0, n_face_samples=2000) <= 1e-9 * (1 + np.abs(V0).max())


# ---------------------------------------------------------------- equivalent / complementary
COPIES = {
    "identical": lambda: (box(), box()),
    "diagonals": lambda: (box(), box(diag=1)),
    "fan": lambda: (box(), box_fan()),
    "fan-diagonals": lambda: (box_fan(), box(diag=1)),
    "split-edge": lambda: (box(diag=1), box_split_edge()),
    "sphere": lambda: (uv_sphere(), uv_sphere()),
    # the same triangles, renumbered, in another order, corners rotated: decided by the
    # exact triangle match before any area is computed
    "reordered": lambda: (uv_sphere(), reordered(uv_sphere())),
}


def reordered(VF, seed=0):
    """The same oriented triangles with vertices renumbered, faces shuffled and each face's
    corners rotated."""
    V, F = VF
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(V))
    new_index = np.empty_like(perm)
    new_index[perm] = np.arange(len(V))
    F2 = new_index[F][rng.permutation(len(F))]
    rows = np.arange(len(F2))[:, None]
    F2 = F2[rows, (np.arange(3)[None, :] + rng.integers(0, 3, len(F2))[:, None]) % 3]
    return np.ascontiguousarray(V[perm]), np.ascontiguousarray(F2)


@pytest.mark.parametrize("kind", list(COPIES))
@pytest.mark.parametrize("op", [OP_UNION, OP_INTERSECTION])
def test_equivalent_union_intersection(kind, op):
    A, B = COPIES[kind]()
    r = raw([A, B], [(OP_PUSH, 0), (OP_PUSH, 1), (op, 2)])
    c = dict(r["counters"])
    assert c["equivalent_operands"] == 1
    assert not r["unbounded"]
    same_set(r["V"], r["F"], *A)


@pytest.mark.parametrize("kind", list(COPIES))
def test_equivalent_difference_empty(kind):
    A, B = COPIES[kind]()
    for ops in ([(OP_PUSH, 0), (OP_PUSH, 1), (OP_DIFFERENCE, 2)],
                [(OP_PUSH, 1), (OP_PUSH, 0), (OP_DIFFERENCE, 2)]):
        r = raw([A, B], ops)
        assert len(r["F"]) == 0 and not r["unbounded"]


@pytest.mark.parametrize("kind", list(COPIES))
def test_complement_of_copy(kind):
    A, B = COPIES[kind]()
    # A ∪ ~A' = all of space (empty mesh, unbounded); A ∩ ~A' = ∅ (empty, bounded)
    r = raw([A, B], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_COMPLEMENT, 0), (OP_UNION, 2)])
    assert len(r["F"]) == 0 and r["unbounded"]
    r = raw([A, B], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_COMPLEMENT, 0), (OP_INTERSECTION, 2)])
    assert len(r["F"]) == 0 and not r["unbounded"]


@pytest.mark.parametrize("kind", list(COPIES))
def test_complementary_operands(kind):
    # B' = B with reversed faces: an inside-out primitive denoting ~A
    A, B = COPIES[kind]()
    Bf = flipped(B)
    r = raw([A, Bf], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    assert dict(r["counters"])["complementary_operands"] == 1
    assert len(r["F"]) == 0 and r["unbounded"]
    r = raw([A, Bf], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_INTERSECTION, 2)])
    assert len(r["F"]) == 0 and not r["unbounded"]
    # A − B' = A ∩ A = A
    r = raw([A, Bf], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_DIFFERENCE, 2)])
    assert not r["unbounded"]
    same_set(r["V"], r["F"], *A)


@pytest.mark.parametrize("kind,by_boundary", [("identical", 1), ("diagonals", 1), ("fan", 1),
                                               ("fan-diagonals", 1), ("split-edge", 0)])
def test_patch_boundaries_decide_equivalence_without_areas_where_they_match(kind, by_boundary):
    # an edge split on one surface only leaves the pair to the exact area test
    A, B = COPIES[kind]()
    r = raw([A, B], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    c = dict(r["counters"])
    assert c["equivalent_operands"] == 1 and c["equivalent_by_boundary"] == by_boundary
    r = raw([A, flipped(B)], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    c = dict(r["counters"])
    assert c["complementary_operands"] == 1 and c["equivalent_by_boundary"] == by_boundary


def test_equivalent_inside_a_larger_tree():
    # (A ∪ A') − S with S a sphere crossing the box: A' merged into A, then the usual work
    A, B = box(), box_fan()
    S = uv_sphere(r=0.8, c=(0.9, 0.7, 0.6))
    r = raw([A, B, S], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2), (OP_PUSH, 2), (OP_DIFFERENCE, 2)])
    c = dict(r["counters"])
    assert c["equivalent_operands"] == 1 and c["primitives"] == 2
    r2 = raw([A, S], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_DIFFERENCE, 2)])
    closed_oriented(r["V"], r["F"])
    assert signed_volume(r["V"], r["F"]) == pytest.approx(signed_volume(r2["V"], r2["F"]), rel=REL)


def test_not_equivalent_when_different():
    # same box, a vertex moved slightly: not equivalent (boxes differ), not merged
    A = box()
    V, F = box()
    V = V.copy()
    V[7] = [1.0, 1.0, 1.0 + 2.0 ** -40]
    r = None
    try:
        r = raw([A, (V, F)], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    except ValueError as exc:  # coplanar contacts are not supported yet
        assert "not supported yet" in str(exc)
    if r is not None:
        assert dict(r["counters"])["equivalent_operands"] == 0


def test_a_copy_sharing_all_but_the_triangles_of_one_moved_vertex_is_not_equivalent():
    # the exact triangle match covers every other triangle; the six around the moved vertex
    # (inside the box: the bounding boxes stay equal) must still be found uncovered
    A = uv_sphere()
    V, F = reordered(A)
    V = V.copy()
    # a vertex extreme in no coordinate (so the bounding boxes stay equal)
    k = int(np.argmin(np.linalg.norm(V - np.array([0.5, 0.5, 0.5]) / np.sqrt(0.75), axis=1)))
    V[k] *= 1 - 2.0 ** -20
    r = raw([A, (V, F)], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    assert dict(r["counters"])["equivalent_operands"] == 0


def test_equivalent_via_harness(ev):
    for op in ("intersection", "union"):
        ci = build_case(f"equivalent:model=spot,op={op}")
        res = ev.evaluate(ci.tree, threads=2)
        V, F = ci.tree.children[0].V, ci.tree.children[0].F
        same_set(res.V, res.F, V, F)
    for op, unb in (("union", True), ("intersection", False)):
        res = ev.evaluate(build_case(f"complementary:model=spot,op={op}").tree, threads=2)
        assert len(res.F) == 0 and res.unbounded == unb


# ---------------------------------------------------------------- disjoint, nested, touching
def test_disjoint_and_nested_boxes_analytic(ev):
    A = Primitive("A", *box())
    B = Primitive("B", *box((3, 0, 0), (4, 1, 1)))       # disjoint
    C = Primitive("C", *box((-0.5, -0.5, -0.5), (0.25, 0.5, 0.5)))  # nested in A
    cases = [
        (Union(A, B), 8 + 1), (Intersection(A, B), 0), (Difference(A, B), 8),
        (Union(A, C), 8), (Intersection(A, C), 0.75), (Difference(A, C), 8 - 0.75),
        (Difference(C, A), 0), (Union(Difference(A, C), B), 8 - 0.75 + 1),
    ]
    for tree, vol in cases:
        res = ev.evaluate(tree, threads=2)
        rep = closed_oriented(res.V, res.F)
        assert abs(rep.volume - vol) <= REL * max(vol, 1), (tree, rep.volume, vol)
        assert not res.unbounded


@pytest.mark.parametrize("spec", [
    "hollow_sphere:op=difference", "hollow_sphere:op=union", "hollow_sphere:op=intersection",
    "disjoint:op=union", "disjoint:op=difference", "disjoint:op=intersection",
])
def test_disjoint_nested_cases_vs_nef(ev, nef, spec):
    tree = build_case(spec).tree
    ours = ev.evaluate(tree, threads=2)
    theirs = nef.evaluate(tree)
    rep = closed_oriented(ours.V, ours.F)
    assert ours.unbounded == theirs.unbounded
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * abs(vt), (rep.volume, vt)
    assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-7


# ---------------------------------------------------------------- T-junctions, zero-area facets
@pytest.mark.parametrize("case", ["opened", "zero_area"])
@pytest.mark.parametrize("op", ["union", "difference"])
def test_repair_equals_closed_original(ev, case, op):
    got = ev.evaluate(build_case(f"{case}:model=spot,op={op}").tree, threads=2)
    ref = ev.evaluate(build_case(f"{case}:model=spot,op={op},reference=1").tree, threads=2)
    rep = closed_oriented(got.V, got.F)
    vr = signed_volume(ref.V, ref.F)
    assert abs(rep.volume - vr) <= REL * abs(vr)
    assert hausdorff(got.V, got.F, ref.V, ref.F, n_face_samples=2000) <= 1e-9


# ---------------------------------------------------------------- every harness case, small
SMALL = [
    "ring_spheres:n=3", "bigcylinder:n=8", "cube_sphere_sphere:res=12",
    "equivalent:model=spot", "equivalent:model=fandisk,op=union",
    "complementary:model=spot", "complementary:model=cheburashka,op=intersection",
    "pair:a=spot,b=homer", "opened:model=spot", "zero_area:model=spot",
    "rotated_copy:model=spot", "hollow_sphere", "disjoint",
    "pair:a=fandisk,b=cheburashka,op=difference", "pair:a=spot,b=spot,op=union",
    "files:tree=(/work/shared/models/spot.obj + /work/shared/models/homer.obj)"
    " * /work/shared/models/spot.obj",
    "cube_grid", "cube_grid:pattern=edge", "cube_grid:pattern=vertex,nz=2",
    "cube_grid:op=intersection,shift=0", "cube_grid:op=union,shift=0",
    "cube_grid:op=difference,shift=0", "cube_grid:op=union,shift=0,flip=1",
    "cube_grid:op=intersection,shift=0,flip=1",
]
# coplanar / degenerate contacts between different primitives: the general path
# (compared with CGAL Nef in tests/test_ncsg_coplanar.py)
SMALL += ["cube_grid:op=union,shift=0.5", "cube_grid:op=union,shift=1"]


@pytest.mark.parametrize("spec", SMALL)
def test_cases_small(ev, spec):
    res = ev.evaluate(build_case(spec).tree, threads=2)
    rep = inspect_mesh(res.V, res.F)
    assert rep.closed and rep.oriented


# ---------------------------------------------------------------- once reported, now evaluated
def test_boxes_sharing_a_face_raw():
    # two boxes sharing a face: coplanar contact between different primitives (general path)
    A, B = box((0, 0, 0), (1, 1, 1)), box((1, 0, 0), (2, 1, 1))
    r = raw([A, B], [(OP_PUSH, 0), (OP_PUSH, 1), (OP_UNION, 2)])
    assert dict(r["counters"])["general_path"] == 1
    assert closed_oriented(r["V"], r["F"]).volume == pytest.approx(2.0, rel=1e-15)


# ---------------------------------------------------------------- non-manifold input (Barki §7)
def test_nonmanifold_grid_alone():
    from csgbench.cases.cube_grid import occupancy, voxel_boundary
    for pat, nz in (("checker", 1), ("edge", 1), ("vertex", 2)):
        occ = occupancy(3, 3, nz, pat)
        V, F = voxel_boundary(occ)
        r = raw([(V, F)], [(OP_PUSH, 0)])
        rep = closed_oriented(r["V"], r["F"])
        assert rep.volume == pytest.approx(float(occ.sum()), rel=1e-12)
        # ~grid: unbounded, the same surface reversed
        r = raw([(V, F)], [(OP_PUSH, 0), (OP_COMPLEMENT, 0)])
        assert r["unbounded"] and inspect_mesh(r["V"], r["F"]).volume == pytest.approx(-float(occ.sum()))


GRID_SPHERES = [((1.03, 0.97, 0.5), 0.4123),      # through the non-manifold edge x = y = 1
                ((1.51, 1.49, 1.0071), 0.9031),   # across the whole grid
                ((1.013, 1.021, 1.007), 0.3311)]  # around a corner of several cubes
GRID_OPS = {
    "G+S": lambda G, S: Union(G, S), "G*S": lambda G, S: Intersection(G, S),
    "G-S": lambda G, S: Difference(G, S), "S-G": lambda G, S: Difference(S, G),
    "~G+S": lambda G, S: Union(Complement(G), S),
}


@pytest.mark.parametrize("pattern", ["checker", "edge", "vertex"])
@pytest.mark.parametrize("sphere", range(len(GRID_SPHERES)))
@pytest.mark.parametrize("expr", list(GRID_OPS))
def test_nonmanifold_grid_with_sphere_vs_nef(ev, nef, pattern, sphere, expr):
    # reference: CGAL Nef on the union of the separate cubes (Nef rejects the grid mesh itself)
    from csgbench.cases.cube_grid import occupancy, voxel_boundary
    nz = 2 if pattern == "vertex" else 1
    occ = occupancy(3, 3, nz, pattern)
    grid = Primitive("grid", *voxel_boundary(occ))
    cubes = Union(*[Primitive(f"c{i}{j}{k}", *box((i, j, k), (i + 1, j + 1, k + 1)))
                    for i, j, k in zip(*np.nonzero(occ))])
    c, rad = GRID_SPHERES[sphere]
    S = Primitive("S", *uv_sphere(n=20, m=12, r=rad, c=c))
    ours = ev.evaluate(GRID_OPS[expr](grid, S), threads=2)
    theirs = nef.evaluate(GRID_OPS[expr](cubes, S))
    rep = closed_oriented(ours.V, ours.F)
    assert ours.unbounded == theirs.unbounded
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * abs(vt), (rep.volume, vt)
    assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-9


# ---------------------------------------------------------------- point contacts (vertex on a face)
def _tetra_touching_top():
    V = np.array([[0.3, 0.1, 1.0], [0.2, 0.3, 2.0], [0.9, -0.4, 2.1], [-0.5, -0.2, 2.3]])
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    if signed_volume(V, F) < 0:
        F = np.ascontiguousarray(F[:, ::-1])
    return V, F


POINT_TREES = {
    "A+S": lambda A, S, T: Union(A, S), "A-S": lambda A, S, T: Difference(A, S),
    "A*S": lambda A, S, T: Intersection(A, S), "A+T": lambda A, S, T: Union(A, T),
    "T-A": lambda A, S, T: Difference(T, A), "A+S+T": lambda A, S, T: Union(A, S, T),
    "(A+T)-S": lambda A, S, T: Difference(Union(A, T), S),
    "~A*T": lambda A, S, T: Intersection(Complement(A), T),
}


@pytest.mark.parametrize("expr", list(POINT_TREES))
def test_point_contacts_vs_nef(ev, nef, expr):
    # S: a sphere whose pole vertex lies exactly on the box's face z = -1 (from outside);
    # T: a tetrahedron with a vertex exactly on the face z = 1
    A = Primitive("A", *box())
    V, F = uv_sphere(n=16, m=10, r=0.5)
    S = Primitive("S", V + np.array([0.1, 0.2, -1.5]), F)
    T = Primitive("T", *_tetra_touching_top())
    tree = POINT_TREES[expr](A, S, T)
    ours = ev.evaluate(tree, threads=2)
    theirs = nef.evaluate(tree)
    assert ours.counters["point_contacts"] > 0
    rep = closed_oriented(ours.V, ours.F)
    assert ours.unbounded == theirs.unbounded
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * max(abs(vt), 1e-300) + 1e-15, (rep.volume, vt)
    if len(theirs.F):
        assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-9


# ---------------------------------------------------------------- equivalent non-manifold grids
def _split_centroids(V, F):
    """Every triangle split into three around its (rounded) centroid; exact for axis-aligned
    faces (the constant coordinate stays exact, the centroid stays inside)."""
    V = np.asarray(V, np.float64)
    C = V[F].mean(axis=1)
    ids = len(V) + np.arange(len(F))
    G = np.concatenate([np.stack([F[:, 0], F[:, 1], ids], 1), np.stack([F[:, 1], F[:, 2], ids], 1),
                        np.stack([F[:, 2], F[:, 0], ids], 1)])
    return np.vstack([V, C]), G.astype(np.int64)


@pytest.mark.parametrize("pattern", ["checker", "edge", "vertex"])
def test_equivalent_grids_via_harness(ev, pattern):
    from csgbench.cases.cube_grid import occupancy, voxel_boundary
    occ = occupancy(3, 3, 2 if pattern == "vertex" else 1, pattern)
    V, F = voxel_boundary(occ)
    G = Primitive("grid", V, F)
    for W, H in (_split_centroids(V, F), (V.copy(), np.ascontiguousarray(np.roll(F, 1, axis=1)))):
        C = Primitive("copy", W, H)
        vol = float(occ.sum())
        for tree, want, unb in ((Union(G, C), vol, False), (Intersection(G, C), vol, False),
                                (Difference(G, C), 0.0, False), (Union(G, Complement(C)), 0.0, True),
                                (Intersection(G, Complement(C)), 0.0, False)):
            res = ev.evaluate(tree, threads=2)
            assert res.counters["equivalent_operands"] == 1
            rep = closed_oriented(res.V, res.F)
            assert res.unbounded == unb
            assert rep.volume == pytest.approx(want, rel=1e-12, abs=1e-12)
        # the copy reversed: complementary operands
        R = Primitive("reversed", W, np.ascontiguousarray(H[:, ::-1]))
        res = ev.evaluate(Union(G, R), threads=2)
        assert res.counters["complementary_operands"] == 1
        assert res.unbounded and len(res.F) == 0


def test_threads_bit_identical_general(ev):
    from csgbench.cases.cube_grid import occupancy, voxel_boundary
    G = Primitive("grid", *voxel_boundary(occupancy(3, 3, 1, "checker")))
    S = Primitive("S", *uv_sphere(n=20, m=12, r=0.4123, c=(1.03, 0.97, 0.5)))
    A, B = Primitive("A", *box()), Primitive("B", *box_fan())
    T = Primitive("T", *_tetra_touching_top())
    for tree in (Difference(G, S), Union(Intersection(A, B), T)):
        r1, r2 = ev.evaluate(tree, threads=1), ev.evaluate(tree, threads=2)
        assert np.array_equal(r1.V, r2.V) and np.array_equal(r1.F, r2.F)


# ---------------------------------------------------------------- edge contacts (an edge on a face)
def _tet(P):
    V = np.array(P, np.float64)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    return (V, F) if signed_volume(V, F) > 0 else (V, np.ascontiguousarray(F[:, ::-1]))


EDGE_TETS = {  # a tetrahedron with an edge lying exactly in the box's top face z = 1
    "above": [[0.3, 0.1, 1.0], [-0.2, 0.4, 1.0], [0.1, 0.2, 1.7], [0.5, 0.6, 1.9]],
    "inside": [[0.3, 0.1, 1.0], [-0.2, 0.4, 1.0], [0.1, 0.2, 0.3], [0.5, 0.6, 0.1]],
    "across_diagonal": [[0.6, -0.3, 1.0], [-0.5, 0.4, 1.0], [0.1, 0.2, 1.7], [0.5, 0.6, 1.9]],
    "to_box_edge": [[0.3, 0.1, 1.0], [1.0, 0.4, 1.0], [0.1, 0.2, 1.7], [0.5, 0.6, 1.9]],
}


@pytest.mark.parametrize("kind", list(EDGE_TETS))
@pytest.mark.parametrize("expr", ["A+T", "A-T", "T-A", "A*T", "~A+T"])
def test_edge_contacts_vs_nef(ev, nef, kind, expr):
    A = Primitive("A", *box())
    T = Primitive("T", *_tet(EDGE_TETS[kind]))
    tree = {"A+T": Union(A, T), "A-T": Difference(A, T), "T-A": Difference(T, A),
            "A*T": Intersection(A, T), "~A+T": Union(Complement(A), T)}[expr]
    ours = ev.evaluate(tree, threads=2)
    theirs = nef.evaluate(tree)
    assert ours.counters["edge_contacts"] > 0
    rep = closed_oriented(ours.V, ours.F)
    assert ours.unbounded == theirs.unbounded
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * max(abs(vt), 1e-12), (rep.volume, vt)
    if len(theirs.F) and len(ours.F):
        assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-9
    else:
        assert len(ours.F) == len(theirs.F) == 0


@pytest.mark.parametrize("expr", ["A+T", "A*T", "A-T", "T-A"])
def test_edge_crossing_vs_nef(ev, nef, expr):
    # the tetrahedron's edge lies in the face and its faces go to both sides: a curve along an
    # edge (once reported; now the general path)
    A = Primitive("A", *box())
    T = Primitive("T", *_tet([[0.3, 0.1, 1.0], [-0.2, 0.4, 1.0], [0.1, 0.2, 1.7], [0.5, 0.6, 0.3]]))
    tree = {"A+T": Union(A, T), "A*T": Intersection(A, T), "A-T": Difference(A, T),
            "T-A": Difference(T, A)}[expr]
    got, ref = ev.evaluate(tree), nef.evaluate(tree)
    assert got.counters["general_path"] == 1
    rep = closed_oriented(got.V, got.F)
    vr = signed_volume(ref.V, ref.F)
    assert abs(rep.volume - vr) <= REL * abs(vr)
    assert hausdorff(got.V, got.F, ref.V, ref.F, n_face_samples=2000) <= 1e-9


# ---------------------------------------------------------------- boxes touching along an edge / at a corner
TOUCHING_BOXES = {
    "edge": lambda: box((1, 1, 0), (2, 2, 1)),
    "part_of_edge": lambda: box((1, 1, 0.5), (2, 2, 1.5)),
    "edge_fan_triangulated": lambda: box_fan((1, 1, 0.25), (2, 2, 0.75)),
    "edge_other_diagonals": lambda: box((1, 1, 0), (2, 2, 1), diag=1),
    "corner": lambda: box((1, 1, 1), (2, 2, 2)),
}


@pytest.mark.parametrize("kind", list(TOUCHING_BOXES))
@pytest.mark.parametrize("expr", ["A+B", "A-B", "A*B", "~A+B", "B-A"])
def test_boxes_touching_along_edge_or_corner(ev, nef, kind, expr):
    A = Primitive("A", *box((0, 0, 0), (1, 1, 1)))
    B = Primitive("B", *TOUCHING_BOXES[kind]())
    tree = {"A+B": Union(A, B), "A-B": Difference(A, B), "A*B": Intersection(A, B),
            "~A+B": Union(Complement(A), B), "B-A": Difference(B, A)}[expr]
    ours = ev.evaluate(tree, threads=2)
    theirs = nef.evaluate(tree)
    rep = closed_oriented(ours.V, ours.F)
    assert ours.unbounded == theirs.unbounded
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * max(abs(vt), 1e-12), (rep.volume, vt)
    # analytic: the boxes' interiors are disjoint
    vb = abs(signed_volume(B.V, B.F))
    want = {"A+B": 1 + vb, "A-B": 1.0, "A*B": 0.0, "~A+B": -1.0, "B-A": vb}[expr]
    assert rep.volume == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_separate_checker_cubes_union_is_the_grid(ev):
    from csgbench.cases.cube_grid import occupancy
    occ = occupancy(3, 3, 1, "checker")
    cubes = [Primitive(f"c{i}{j}{k}", *box((i, j, k), (i + 1, j + 1, k + 1)))
             for i, j, k in zip(*np.nonzero(occ))]
    res = ev.evaluate(Union(*cubes), threads=2)
    rep = closed_oriented(res.V, res.F)
    assert rep.volume == pytest.approx(float(occ.sum()), rel=1e-12)
    assert res.counters["edge_contacts"] > 0


def test_boxes_sharing_a_face(ev):
    A = Primitive("A", *box((0, 0, 0), (1, 1, 1)))
    B = Primitive("B", *box((1, 0, 0), (2, 1, 1)))
    res = ev.evaluate(Union(A, B))
    assert closed_oriented(res.V, res.F).volume == pytest.approx(2.0, rel=1e-15)


@pytest.mark.parametrize("expr", ["A+B+T", "(A+T)-B", "T+(A-B)"])
def test_a_vertex_touching_an_edge_of_a_face_output_whole_splits_that_edge_vs_nef(ev, nef, expr):
    # T's apex lies exactly inside the box's edge y = z = 1 and T touches A nowhere else: the
    # two faces of A at that edge make no piece and are output whole, yet the apex must split
    # their edge (no T-junction). B shares A's bottom plane: the general path.
    A = Primitive("A", *box())
    B = Primitive("B", *box((-0.5, -0.5, -1), (0.5, 0.5, -0.2)))
    T = Primitive("T", *_tet([[0.0, 1.0, 1.0], [0.1, 1.5, 1.6], [0.5, 1.7, 1.2], [-0.4, 1.6, 1.3]]))
    tree = {"A+B+T": Union(A, B, T), "(A+T)-B": Difference(Union(A, T), B),
            "T+(A-B)": Union(T, Difference(A, B))}[expr]
    ours, theirs = ev.evaluate(tree), nef.evaluate(tree)
    assert ours.counters["general_path"] == 1
    # (closed and oriented either way: the apex is also a corner of a triangle of A's top)
    apex = np.flatnonzero(np.all(ours.V == [0.0, 1.0, 1.0], axis=1))
    on_top = np.all(ours.V[ours.F][:, :, 2] == 1.0, axis=1)
    assert len(apex) == 1 and np.any(np.isin(ours.F[on_top], apex))
    rep = closed_oriented(ours.V, ours.F)
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * abs(vt), (rep.volume, vt)
    assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-9


# ---------------------------------------------------------------- T-junctions
def _vertices_inside_edges(V, F, tol=1e-12):
    """(vertex, edge) pairs with the vertex inside the edge, more than tol from its ends and
    less than tol from its line (the output's coordinates are its exact points rounded)."""
    E = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    found = []
    for a, b in E:
        d = V[b] - V[a]
        L = np.linalg.norm(d)
        w = V - V[a]
        t = (w @ d) / L
        off = np.linalg.norm(np.cross(d, w), axis=1) / L
        on = (off < tol) & (t > tol) & (t < L - tol)
        on[[a, b]] = False
        found += [(int(r), (int(a), int(b))) for r in np.flatnonzero(on)]
    return found


def test_t_junctions_of_a_lattice_are_split_and_the_output_is_conforming(ev):
    # Bars along x minus bars along y sharing their bottom and top planes (thingiCSG's
    # 50x50.scad, 4 by 4): every cut face's tessellation keeps points its neighbours do not
    # (the bars' own face diagonals cross the cuts), so edges along the cuts meet points
    # inside them. The output must be closed, manifold, and have no vertex inside an edge.
    n, d = 4, 0.25
    xs = Union(*[Primitive(f"x{i}", *box((i * d, 0, 0), (i * d + d / 2, 1, d / 2))) for i in range(n)])
    ys = Union(*[Primitive(f"y{i}", *box((0, i * d, 0), (1, i * d + d / 2, d / 2))) for i in range(n)])
    res = ev.evaluate(Difference(xs, ys))
    assert res.counters["general_path"] == 1
    assert res.counters["general_tjunction_splits"] > 0
    rep = closed_oriented(res.V, res.F)
    assert rep.manifold, rep
    assert rep.volume == pytest.approx(n * n * (d / 2) ** 2 * (d / 2), rel=1e-15)
    assert _vertices_inside_edges(res.V, res.F) == []


# ---------------------------------------------------------------- pseudo-intersections in convex operands
def _rotated_box(angle_deg, lo=(-0.5, -0.5, -0.5), hi=(0.5, 0.5, 0.5), shift=(0.0, 0.0)):
    V, F = box(lo, hi)
    a = np.radians(angle_deg)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    return V @ R.T + [shift[0], shift[1], 0.0], F


@pytest.mark.parametrize("expr", ["union", "intersection", "gear"])
def test_pieces_inside_or_outside_a_convex_operand_fixing_the_tree_are_dropped_vs_nef(ev, nef, expr):
    # Rotated copies of one box sharing its top and bottom planes (thingiCSG's multi_rot_cube):
    # each side is crossed by every other copy's sides, mostly where a third copy already holds
    # the point (a union: the tree does not depend on the side's box there) or where a third
    # one does not (an intersection). The pieces end on the shared planes, so no box around
    # them lies strictly inside a copy: the ends are placed by their edges' vertices, exactly.
    n = 9
    copies = [Primitive(f"c{i}", *_rotated_box(i * 90.0 / n + 3.0)) for i in range(n)]
    if expr == "union":
        tree = Union(*copies)
    elif expr == "intersection":
        tree = Intersection(*[Primitive(f"c{i}", *_rotated_box(i * 37.0 + 5.0, shift=(0.03 * (i % 3), 0.02 * (i % 2))))
                              for i in range(n)])
    else:
        big = [Primitive(f"b{i}", *_rotated_box(i * 90.0 / n + 1.0, (-1, -1, -0.5), (1, 1, 0.5))) for i in range(n)]
        tree = Difference(Union(*big), Union(*copies))
    ours, theirs = ev.evaluate(tree), nef.evaluate(tree)
    assert ours.counters["general_path"] == 1
    assert ours.counters["general_convex_killed_pieces"] > 0
    rep = closed_oriented(ours.V, ours.F)
    assert rep.manifold, rep
    vt = signed_volume(theirs.V, theirs.F)
    assert abs(rep.volume - vt) <= REL * abs(vt), (rep.volume, vt)
    assert hausdorff(ours.V, ours.F, theirs.V, theirs.F, n_face_samples=2000) <= 1e-9


def test_a_piece_along_a_face_edge_is_kept_though_inside_a_convex_operand(ev):
    # thingiCSG's BasWheel: spokes minus cylinders, their caps flush with the wheel's. Where a
    # cap's plane cuts a spoke's side exactly along the side's top edge inside a subtracted
    # cylinder, that piece is the edge's barrier between the side (which the cylinder makes
    # irrelevant) and the cap (coincident with another cap, output as the lowest copy even
    # there). Dropped as a pseudo-intersection, the two faces' groups merged and parts of the
    # caps were lost (65 boundary edges).
    from csgbench.evaluator.adapter import flatten
    from csgbench.harness.exact_match import same_triangles
    fl = flatten(build_case("scad:file=thingicsg/Presentation/21_BasWheel.scad").tree)
    res, plain = (_ncsg.evaluate(fl.V, fl.F, fl.names, fl.ops, threads=2, convex_kill=ck) for ck in (True, False))
    assert res["counters"]["general_convex_killed_pieces"] > 0
    rep = closed_oriented(res["V"], res["F"])
    assert rep.manifold and rep.boundary_edges == 0, rep
    same, why = same_triangles(res["V"], res["F"], plain["V"], plain["F"])
    assert same, why
