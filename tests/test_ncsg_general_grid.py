"""The general path drops pseudo-intersections the grid knows (evaluator/src/general.hpp).

A piece on a face in cells killed for the face's primitive (cell_trim.hpp) is dropped before
its points are built; the groups it would have split are decided by their own labels and
carry none. This changes the work, never the result: each scene is evaluated with cell
trimming (the default) and without, and the outputs must be the same oriented triangles.
Also: primitives used at several leaves (merged equivalent operands) kill cells too.
"""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.evaluator.adapter import OP_DIFFERENCE, OP_INTERSECTION, OP_PUSH, OP_UNION
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.mesh import inspect_mesh

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built")

_QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def turned_box(angle, half=(1.0, 1.0, 1.0), z0=0.0):
    """A box of half extents `half`, turned by `angle` about the z axis, shifted by z0:
    its caps stay in the planes z = z0 +- half[2] (coplanar with every other such box)."""
    c, s = np.cos(angle), np.sin(angle)
    V = []
    for x in (-half[0], half[0]):
        for y in (-half[1], half[1]):
            for z in (-half[2], half[2]):
                V.append((c * x - s * y, s * x + c * y, z0 + z))
    F = []
    for a, b, cc, d in _QUADS:
        F += [(a, b, cc), (a, cc, d)]
    return np.array(V, np.float64), np.array(F, np.int64)


def evaluate(meshes, ops, cell_trim=True, threads=2):
    Vs = [np.ascontiguousarray(V) for V, _ in meshes]
    Fs = [np.ascontiguousarray(F) for _, F in meshes]
    return _ncsg.evaluate(Vs, Fs, [f"P{i}" for i in range(len(meshes))],
                          np.array(ops, np.int64).reshape(-1, 2), threads=threads,
                          cell_trim=cell_trim)


def chain(n, op):
    """ops of P0 op P1 op ... op P(n-1), left to right"""
    ops = [(OP_PUSH, 0)]
    for i in range(1, n):
        ops += [(OP_PUSH, i), (op, 2)]
    return ops


def star(n, layers=2):
    """n boxes turned by multiples of 180/n degrees, in `layers` overlapping layers: the
    caps of one layer are coplanar, the layers' sides cut each other (nasty_gear-like)"""
    meshes = []
    for k in range(layers):
        for i in range(n):
            meshes.append(turned_box(np.pi * i / n, (2.0 - 0.5 * k, 2.0 - 0.5 * k, 1.0), z0=0.5 * k))
    return meshes


def same_with_and_without_grid(meshes, ops):
    with_grid = evaluate(meshes, ops, True)
    without = evaluate(meshes, ops, False)
    same, why = same_triangles(with_grid["V"], with_grid["F"], without["V"], without["F"])
    assert same, why
    rep = inspect_mesh(with_grid["V"], with_grid["F"])
    assert rep.closed and rep.oriented, rep
    return dict(with_grid["counters"]), dict(without["counters"])


def test_union_of_turned_boxes_drops_killed_pieces_and_keeps_the_output():
    meshes = star(12)
    c, _ = same_with_and_without_grid(meshes, chain(len(meshes), OP_UNION))
    assert c["general_path"] == 1
    assert c["general_killed_pieces"] > 0


def test_killed_groups_take_no_ray():
    meshes = star(12)
    c, c0 = same_with_and_without_grid(meshes, chain(len(meshes), OP_UNION))
    assert c["general_killed_groups"] > 0
    assert c0["general_killed_groups"] == 0


@pytest.mark.parametrize("op", [OP_INTERSECTION, OP_DIFFERENCE])
def test_other_operations_keep_the_output(op):
    meshes = star(8)
    # (a union of the first layer, then op with the union of the second)
    n = len(meshes) // 2
    ops = chain(n, OP_UNION)
    ops += [(OP_PUSH, n)]
    for i in range(n + 1, 2 * n):
        ops += [(OP_PUSH, i), (OP_UNION, 2)]
    ops += [(op, 2)]
    same_with_and_without_grid(meshes, ops)


def test_dropping_is_the_same_for_one_and_two_threads():
    meshes = star(10)
    ops = chain(len(meshes), OP_UNION)
    one, two = evaluate(meshes, ops, threads=1), evaluate(meshes, ops, threads=2)
    assert (one["V"] == two["V"]).all() and (one["F"] == two["F"]).all()


def test_primitives_at_several_leaves_kill_cells():
    # every box twice (separate, equivalent primitives: merged into one used at two leaves)
    base = star(8, layers=1)
    meshes = [m for m in base for _ in range(2)]
    c, c0 = same_with_and_without_grid(meshes, chain(len(meshes), OP_UNION))
    assert c["equivalent_operands"] > 0
    assert c["cell_trim_cells"] > 0
    assert c0["cell_trim_cells"] == 0


@pytest.mark.parametrize("op", [OP_UNION, OP_INTERSECTION, OP_DIFFERENCE])
def test_pieces_dropped_inside_or_outside_convex_operands_change_the_work_not_the_result(op):
    # turned boxes with shared caps: most crossings of their sides lie strictly inside (a
    # union), outside (an intersection) or inside a subtracted box (a difference) of a third
    # box, on segments ending on the shared caps; dropping them must give the same triangles
    meshes = star(9, layers=2)
    ops = chain(len(meshes), op)
    with_ck = _ncsg.evaluate([np.ascontiguousarray(V) for V, _ in meshes],
                             [np.ascontiguousarray(F) for _, F in meshes],
                             [f"P{i}" for i in range(len(meshes))], np.array(ops, np.int64).reshape(-1, 2),
                             threads=2)
    without = _ncsg.evaluate([np.ascontiguousarray(V) for V, _ in meshes],
                             [np.ascontiguousarray(F) for _, F in meshes],
                             [f"P{i}" for i in range(len(meshes))], np.array(ops, np.int64).reshape(-1, 2),
                             threads=2, convex_kill=False)
    assert with_ck["counters"]["general_path"] == 1
    assert with_ck["counters"]["general_convex_killed_pieces"] > 0
    assert without["counters"]["general_convex_killed_pieces"] == 0
    rep = inspect_mesh(with_ck["V"], with_ck["F"])
    assert rep.closed and rep.oriented and rep.manifold, rep
    same, why = same_triangles(with_ck["V"], with_ck["F"], without["V"], without["F"])
    assert same, why
