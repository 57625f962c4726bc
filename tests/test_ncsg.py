"""Tests of our evaluator ``ncsg`` against exact oracles.

The oracle is libigl's exact CGAL-based binary Boolean (``igl.copyleft.cgal.mesh_boolean``)
applied pairwise over the tree, with complements carried as a flag (De Morgan), and CGAL Nef
(``csgbench.baselines.cgal_nef``) when its module is built. Shapes are in general position (rotations
by irrational-ish angles, generic offsets), which is what ncsg handles today.
"""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from csgbench.cases import shapes
from csgbench.harness.mesh import inspect_mesh, signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union, format_tree

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built; run make build")
igl_cgal = pytest.importorskip("igl.copyleft.cgal")

from csgbench.evaluator.adapter import Ncsg, flatten  # noqa: E402

REL = 1e-9


# ---------------------------------------------------------------- shapes
def rotation(axis, angle):
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def random_rotation(rng):
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def place(V, R=None, t=(0, 0, 0), s=1.0):
    W = np.asarray(V, dtype=np.float64) * s
    if R is not None:
        W = W @ R.T
    return np.ascontiguousarray(W + np.asarray(t, dtype=np.float64))


def uv_sphere(n=12, m=8):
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
    return V.astype(np.float64), np.vstack(F).astype(np.int64)


def box():
    V = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int64)
    return V, F


def cylinder(n=16):
    a = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(a), np.sin(a)], 1)
    V = np.vstack([np.c_[ring, -np.ones(n)], np.c_[ring, np.ones(n)], [[0, 0, -1], [0, 0, 1]]])
    j = np.arange(n)
    jn = (j + 1) % n
    cb, ct = 2 * n, 2 * n + 1
    F = np.vstack([np.stack([j, jn, n + jn], 1), np.stack([j, n + jn, n + j], 1),
                   np.stack([np.full(n, cb), jn, j], 1), np.stack([np.full(n, ct), n + j, n + jn], 1)])
    return V.astype(np.float64), F.astype(np.int64)


def torus():
    """A 16 by 8 torus, tube radius 0.35 about the unit circle."""
    return shapes.torus((0.0, 0.0, 0.0), 1.0, 0.35, 16, 8)


SHAPES = {"sphere": uv_sphere, "box": box, "cylinder": cylinder, "torus": torus}


def prim(name, shape, R, t, s=1.0):
    V, F = SHAPES[shape]()
    return Primitive(name, place(V, R, t, s), F)


def pair(kind):
    """Two overlapping primitives in general position."""
    R1 = rotation([0.3, 0.5, 0.8], 0.7137)
    R2 = rotation([0.9, -0.2, 0.4], 1.1731)
    if kind == "sphere-sphere":
        return prim("A", "sphere", R1, (0, 0, 0)), prim("B", "sphere", R2, (0.61, 0.37, 0.23), 0.83)
    if kind == "box-sphere":
        return prim("A", "box", R1, (0.05, 0.02, 0.01), 0.8), prim("B", "sphere", R2, (0.7, 0.45, 0.31))
    if kind == "cylinder-torus":
        return prim("A", "cylinder", R1, (0.02, 0.01, 0.03), 0.6), prim("B", "torus", R2, (0.31, 0.17, 0.11))
    if kind == "box-box":
        return prim("A", "box", R1, (0, 0, 0)), prim("B", "box", R2, (0.73, 0.41, 0.29), 0.9)
    raise KeyError(kind)


PAIRS = ["sphere-sphere", "box-sphere", "cylinder-torus", "box-box"]


# ---------------------------------------------------------------- the oracle
def _bool(a, b, op):
    (Va, Fa), (Vb, Fb) = a, b
    ea, eb = len(Fa) == 0, len(Fb) == 0
    if op == "union":
        if ea:
            return b
        if eb:
            return a
    elif op == "intersection":
        if ea or eb:
            return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    elif op == "minus":
        if ea:
            return a
        if eb:
            return a
    V, F, _ = igl_cgal.mesh_boolean(np.asarray(Va, np.float64), np.asarray(Fa, np.int64),
                                    np.asarray(Vb, np.float64), np.asarray(Fb, np.int64), op)
    return np.asarray(V, np.float64), np.asarray(F, np.int64)


def _union(x, y):
    (a, ca), (b, cb) = x, y
    if not ca and not cb:
        return _bool(a, b, "union"), False
    if ca and cb:
        return _bool(a, b, "intersection"), True
    if ca:
        return _bool(a, b, "minus"), True
    return _bool(b, a, "minus"), True


def _inter(x, y):
    (a, ca), (b, cb) = x, y
    if not ca and not cb:
        return _bool(a, b, "intersection"), False
    if ca and cb:
        return _bool(a, b, "union"), True
    if ca:
        return _bool(b, a, "minus"), False
    return _bool(a, b, "minus"), False


def oracle(node):
    """(mesh, complemented): the set is the mesh's inside, or its outside if complemented."""
    if isinstance(node, Primitive):
        if signed_volume(node.V, node.F) < 0:
            return (node.V, node.F[:, ::-1].copy()), True
        return (node.V, node.F), False
    if isinstance(node, Complement):
        m, c = oracle(node.child)
        return m, not c
    parts = [oracle(c) for c in node.children]
    if isinstance(node, Union):
        acc = parts[0]
        for p in parts[1:]:
            acc = _union(acc, p)
        return acc
    if isinstance(node, Intersection):
        acc = parts[0]
        for p in parts[1:]:
            acc = _inter(acc, p)
        return acc
    acc = parts[0]
    for p in parts[1:]:
        (m, c) = p
        acc = _inter(acc, (m, not c))
    return acc


def oracle_volume(tree):
    (V, F), comp = oracle(tree)
    vol = signed_volume(V, F)
    return (-vol if comp else vol), comp


def check_result(res, tree):
    rep = inspect_mesh(res.V, res.F)
    assert rep.closed, f"{format_tree(tree)}: not closed ({rep.boundary_edges} boundary edges)"
    assert rep.oriented, f"{format_tree(tree)}: not oriented"
    assert rep.manifold, f"{format_tree(tree)}: not manifold"
    assert rep.degenerate_faces == 0
    want, unbounded = oracle_volume(tree)
    assert res.unbounded == unbounded, format_tree(tree)
    got = rep.volume
    assert abs(got - want) <= REL * max(abs(want), 1e-300) + 1e-14, \
        f"{format_tree(tree)}: volume {got!r}, oracle {want!r}"
    return rep


@pytest.fixture(scope="module")
def ev():
    e = Ncsg()
    e.check_available()
    return e


# ---------------------------------------------------------------- Sheng's Eq. (1) on two primitives
EXPRS = {
    "A+B": lambda A, B: Union(A, B),
    "A*B": lambda A, B: Intersection(A, B),
    "A-B": lambda A, B: Difference(A, B),
    "B-A": lambda A, B: Difference(B, A),
    "~A*B": lambda A, B: Intersection(Complement(A), B),
    "A*~B": lambda A, B: Intersection(A, Complement(B)),
    "~(A+B)": lambda A, B: Complement(Union(A, B)),
    "A+~B": lambda A, B: Union(A, Complement(B)),
    "~A+~B": lambda A, B: Union(Complement(A), Complement(B)),
}


@pytest.mark.parametrize("kind", PAIRS)
@pytest.mark.parametrize("expr", list(EXPRS))
def test_two_primitives(ev, kind, expr):
    A, B = pair(kind)
    tree = EXPRS[expr](A, B)
    res = ev.evaluate(tree, threads=2)
    check_result(res, tree)
    assert res.counters["intersecting_pairs"] > 0


def test_cgal_nef_agrees(ev):
    if importlib.util.find_spec("csgbench.baselines._cgal") is None:
        pytest.skip("csgbench.baselines._cgal is not built")
    from csgbench.harness.registry import get_evaluator
    from csgbench.harness.evaluator import Unavailable
    try:
        nef = get_evaluator("cgal-nef")
        nef.check_available()
    except Unavailable as exc:
        pytest.skip(str(exc))
    A, B = pair("box-sphere")
    for expr in ("A+B", "A*B", "A-B", "~(A+B)"):
        tree = EXPRS[expr](A, B)
        ours = ev.evaluate(tree)
        theirs = nef.evaluate(tree)
        assert ours.unbounded == theirs.unbounded
        vo, vt = signed_volume(ours.V, ours.F), signed_volume(theirs.V, theirs.F)
        assert abs(vo - vt) <= REL * abs(vt), (expr, vo, vt)


# ---------------------------------------------------------------- many primitives
def random_tree(rng, n):
    shape_names = list(SHAPES)
    leaves = []
    for i in range(n):
        shape = shape_names[rng.integers(len(shape_names))]
        leaves.append(prim(f"p{i}", shape, random_rotation(rng), rng.uniform(-0.6, 0.6, 3),
                           rng.uniform(0.5, 0.9)))
    nodes = list(leaves)
    while len(nodes) > 1:
        k = int(rng.integers(2, min(4, len(nodes)) + 1))
        idx = sorted(rng.choice(len(nodes), size=k, replace=False))
        kids = [nodes[i] for i in idx]
        op = rng.choice(["union", "inter", "diff", "diff"])
        node = {"union": Union, "inter": Intersection, "diff": Difference}[op](*kids)
        if rng.random() < 0.15:
            node = Complement(node)
        nodes = [x for i, x in enumerate(nodes) if i not in idx] + [node]
    return nodes[0]


@pytest.mark.parametrize("seed", range(12))
def test_random_trees(ev, seed):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(3, 11))
    tree = random_tree(rng, n)
    res = ev.evaluate(tree, threads=2)
    check_result(res, tree)


def test_nary_union_of_many_spheres(ev):
    rng = np.random.default_rng(7)
    ring = prim("ring", "torus", rotation([0.1, 0.2, 1.0], 0.3), (0, 0, 0), 1.0)
    spheres = [prim(f"s{i}", "sphere", random_rotation(rng),
                    (np.cos(a) + rng.uniform(-0.05, 0.05), np.sin(a) + rng.uniform(-0.05, 0.05),
                     rng.uniform(-0.05, 0.05)), 0.22)
               for i, a in enumerate(np.linspace(0, 2 * np.pi, 12, endpoint=False) + 0.1)]
    tree = Difference(ring, Union(*spheres))
    res = ev.evaluate(tree, threads=2)
    check_result(res, tree)
    assert res.counters["rays"] >= 1
    assert res.counters["intra_primitive_groups"] > len(spheres)


def test_pseudo_intersections_do_not_split_faces(ev):
    """Cube + Sphere1 * Sphere2 (Sheng Fig. 16): the part of Sphere1 x Sphere2 inside the cube
    is not in the output; its segments must not cut the output's faces."""
    R = rotation([0.2, 0.7, 0.4], 0.4321)
    cube = prim("cube", "box", R, (0, 0, 0), 0.7)
    s1 = prim("s1", "sphere", rotation([1, 0.3, 0.2], 0.3), (0.45, 0.1, 0.05), 0.8)
    s2 = prim("s2", "sphere", rotation([0.1, 1, 0.3], 0.9), (0.2, 0.55, 0.12), 0.8)
    tree = Union(cube, Intersection(s1, s2))
    res = ev.evaluate(tree)
    check_result(res, tree)
    assert res.counters["pseudo_pieces"] > 0
    assert res.counters["retessellated_faces"] > 0


# ---------------------------------------------------------------- unbounded sets
def test_complement_of_one(ev):
    A, _ = pair("sphere-sphere")
    res = ev.evaluate(Complement(A))
    assert res.unbounded
    assert len(res.F) == len(A.F)
    assert signed_volume(res.V, res.F) == pytest.approx(-signed_volume(A.V, A.F), rel=1e-12)


def test_inside_out_primitive_is_its_outside(ev):
    A, B = pair("box-sphere")
    Bout = Primitive("Bout", B.V, B.F[:, ::-1].copy())
    res = ev.evaluate(Intersection(A, Bout))
    ref = ev.evaluate(Difference(A, B))
    assert not res.unbounded
    assert signed_volume(res.V, res.F) == pytest.approx(signed_volume(ref.V, ref.F), rel=1e-12)
    res2 = ev.evaluate(Bout)
    assert res2.unbounded


def test_everything_and_nothing(ev):
    A, B = pair("sphere-sphere")
    full = ev.evaluate(Union(A, Complement(A)))
    assert full.unbounded and len(full.F) == 0
    empty = ev.evaluate(Difference(A, A))
    assert not empty.unbounded and len(empty.F) == 0
    same = ev.evaluate(Union(A, A))
    assert signed_volume(same.V, same.F) == pytest.approx(signed_volume(A.V, A.F), rel=1e-12)
    # disjoint: intersection empty, union = both
    far = Primitive("far", B.V + 10.0, B.F)
    assert len(ev.evaluate(Intersection(A, far)).F) == 0
    u = ev.evaluate(Union(A, far))
    assert len(u.F) == len(A.F) + len(far.F)


# ---------------------------------------------------------------- bad input
def _err(ev, tree):
    with pytest.raises(ValueError) as ei:
        ev.evaluate(tree)
    return str(ei.value)


def test_bad_input_messages(ev):
    A, B = pair("sphere-sphere")
    V, F = B.V.copy(), B.F.copy()
    msg = _err(ev, Union(A, Primitive("open", V, F[1:])))
    assert "primitive 1 'open'" in msg and "not closed" in msg
    Vn = V.copy()
    Vn[3, 1] = np.nan
    msg = _err(ev, Union(A, Primitive("nan", Vn, F)))
    assert "primitive 1 'nan'" in msg and "non-finite" in msg
    Fo = F.copy()
    Fo[0, 0] = len(V) + 5
    msg = _err(ev, Union(A, Primitive("oob", V, Fo)))
    assert "primitive 1 'oob'" in msg and "out of range" in msg
    Ff = F.copy()
    Ff[0] = Ff[0, ::-1]
    msg = _err(ev, Union(A, Primitive("flipped", V, Ff)))
    assert "primitive 1 'flipped'" in msg and "oriented" in msg
    # two overlapping spheres in one mesh: self-intersecting
    V2 = np.vstack([V, V + 0.3])
    F2 = np.vstack([F, F + len(V)])
    msg = _err(Ncsg(strict=True), Intersection(A, Primitive("cow", V2, F2)))
    assert "primitive 1 'cow'" in msg and "self-intersecting" in msg
    # the check can be switched off (then a self-intersecting input is the caller's problem)
    Ncsg(validate=False).evaluate(Union(A, B))


def _exact_midpoint_edge(V, F):
    for f in range(len(F)):
        for k in range(3):
            u, v = F[f, k], F[f, (k + 1) % 3]
            m = 0.5 * (V[u] + V[v])
            if np.all(m - V[u] == 0.5 * (V[v] - V[u])):  # the midpoint is exact
                return f, k, m
    raise AssertionError("no edge with an exact midpoint")


def test_zero_area_slivers_and_t_junctions_are_repaired(ev):
    """A geometrically closed primitive with T-junctions, closed by a collinear sliver or left
    combinatorially open, is repaired exactly and gives the same result."""
    A, B = pair("box-sphere")
    V, F = B.V, B.F
    f, k, m = _exact_midpoint_edge(V, F)
    u, v, w = F[f, k], F[f, (k + 1) % 3], F[f, (k + 2) % 3]
    V2 = np.vstack([V, m])
    mi = len(V)
    rest = np.delete(F, f, axis=0)
    split = np.array([[u, mi, w], [mi, v, w]])
    opened = Primitive("opened", V2, np.vstack([rest, split]))            # T-junction
    sliver = Primitive("sliver", V2, np.vstack([rest, split, [[mi, u, v]]]))  # closed by a sliver
    ref = ev.evaluate(Difference(A, B))
    for P in (opened, sliver):
        res = ev.evaluate(Difference(A, P))
        rep = inspect_mesh(res.V, res.F)
        assert rep.closed and rep.oriented
        assert rep.volume == pytest.approx(signed_volume(ref.V, ref.F), rel=1e-12)
    # a real hole is still an error
    msg = _err(ev, Union(A, Primitive("holed", V2, np.vstack([rest, split[:1]]))))
    assert "primitive 1 'holed'" in msg and "not closed" in msg


def test_degenerate_configurations_take_the_general_path(ev):
    # coplanar faces: two axis-aligned boxes sharing the plane z = 1 (once reported as not
    # supported; now evaluated exactly by the general path, tests/test_ncsg_coplanar.py)
    V, F = box()
    A = Primitive("a", V, F)
    B = Primitive("b", V * np.array([0.5, 0.5, 1.0]) + np.array([0.31, 0.27, 0.0]), F)
    res = ev.evaluate(Union(A, B))
    assert res.counters["general_path"] == 1
    rep = inspect_mesh(res.V, res.F)
    assert rep.closed and rep.oriented
    assert abs(rep.volume - 8.0) <= 1e-12


# ---------------------------------------------------------------- determinism, plumbing
def test_threads_bit_identical(ev):
    rng = np.random.default_rng(99)
    tree = random_tree(rng, 6)
    r1 = ev.evaluate(tree, threads=1)
    r2 = ev.evaluate(tree, threads=2)
    assert np.array_equal(r1.V, r2.V) and np.array_equal(r1.F, r2.F)
    assert r1.unbounded == r2.unbounded
    assert r1.threads == 1 and r2.threads == 2


def test_stats_and_flatten(ev):
    A, B = pair("box-sphere")
    res = ev.evaluate(Difference(A, B))
    for k in ("validate", "octree", "intersection", "tessellate", "classification", "output"):
        assert k in res.phases and res.phases[k] >= 0
    for k in ("critical_cells", "candidate_pairs", "intersecting_pairs", "intersected_faces",
              "inter_primitive_groups", "intra_primitive_groups", "rays", "faces_trimmed_early"):
        assert k in res.counters
    flat = flatten(Union(A, Difference(B, A), Complement(B)))
    assert len(flat.V) == 2
    assert flat.ops.tolist() == [[0, 0], [0, 1], [0, 0], [3, 2], [0, 1], [4, 0], [1, 3]]


def test_registry_entry():
    from csgbench.harness.registry import describe
    info = describe("ncsg")
    assert info.available, info.reason
    assert info.capabilities["exact"] and info.capabilities["nary"]
