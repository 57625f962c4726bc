"""The self-intersection test's shortcuts (evaluator/src/validate.cpp): vertex umbrellas
certified as height fields, triangles whose boxes only touch decided in the touching plane,
edge partners of different plane classes. Each shortcut must still reject what it should."""
from __future__ import annotations

import re

import numpy as np
import pytest

pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built; run make build")

from csgbench.evaluator.adapter import Ncsg  # noqa: E402
from csgbench.harness.tree import Difference, Primitive, Union  # noqa: E402


def tetra(offset, flip=False):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float) + offset
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    if flip:
        V = V * np.array([1.0, 1.0, -1.0])
        F = F[:, ::-1]
    return V, F


def two_shells(*shells):
    Vs, Fs, n = [], [], 0
    for V, F in shells:
        Vs.append(V)
        Fs.append(F + n)
        n += len(V)
    return np.vstack(Vs), np.vstack(Fs)


def big_box():
    V = np.array([[x, y, z] for x in (-3, 3) for y in (-3, 3) for z in (-3, 3)], dtype=float)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return Primitive("box", V, F)


def run(mesh):
    # strict: these tests are about the exact self-intersection test itself
    V, F = mesh
    return Ncsg(strict=True).evaluate(Difference(big_box(), Primitive("m", V, F)))


def test_touching_boxes_apart_is_valid():
    # two tetrahedra, one above z = 0 and one mirrored below it: their boxes touch in the
    # plane z = 0 but the triangles there do not meet (the lower one is moved off)
    up = tetra((0.0, 0.0, 0.0))
    down = tetra((0.6, 0.6, 0.0), flip=True)
    res = run(two_shells(up, down))
    assert len(res.F) > 12


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.2, 0.2, 0.0), (0.5, 0.5, 0.0), (1.0, 0.0, 0.0)])
def test_touching_boxes_meeting_is_self_intersecting(offset):
    # the same with the lower tetrahedron's triangles meeting the upper one's in z = 0:
    # overlapping triangles, a vertex on an edge, two vertices at one point
    up = tetra((0.0, 0.0, 0.0))
    down = tetra(offset, flip=True)
    with pytest.raises(ValueError, match="self-intersecting"):
        run(two_shells(up, down))


def test_umbrella_winding_twice_is_self_intersecting():
    # a flat fan around v winding twice (ring points on two radii) closed by a cone below:
    # combinatorially a sphere, every triangle fine on its own, the fan overlaps itself
    m = 7
    ang = 2 * np.pi * np.arange(2 * m) / m
    rad = np.where(np.arange(2 * m) < m, 1.0, 2.0)
    ring = np.column_stack([rad * np.cos(ang), rad * np.sin(ang), np.zeros(2 * m)])
    V = np.vstack([ring, [0, 0, 0], [0, 0, -1]])
    v, w, n = 2 * m, 2 * m + 1, 2 * m
    F = [[v, i, (i + 1) % n] for i in range(n)] + [[w, (i + 1) % n, i] for i in range(n)]
    with pytest.raises(ValueError, match="self-intersecting") as err:
        run((V, np.array(F)))
    # (the pair reported, the smallest, is two of the fan's triangles, faces 0 to n - 1)
    faces = [int(x) for x in re.search(r"faces (\d+) and (\d+)", str(err.value)).groups()]
    assert max(faces) < n, str(err.value)


def test_umbrella_winding_once_is_valid():
    m = 7
    ang = 2 * np.pi * np.arange(m) / m
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(m)])
    V = np.vstack([ring, [0, 0, 0], [0, 0, -1]])
    v, w = m, m + 1
    F = [[v, i, (i + 1) % m] for i in range(m)] + [[w, (i + 1) % m, i] for i in range(m)]
    res = Ncsg().evaluate(Union(Primitive("cone", V, np.array(F))))
    assert len(res.F) == 2 * m


def _spiral_fan(turns, m=9):
    # a flat fan in z = 0 from v (the origin) to ring points on a spiral (radius growing, so
    # all distinct) spanning `turns` of a full turn, closed by a cone below and two walls
    # through v: v's umbrella is no height field (the walls), so the fan's own chain decides
    ang = 2 * np.pi * turns * np.arange(m + 1) / m
    rad = 1.0 + np.arange(m + 1) / m
    ring = np.column_stack([rad * np.cos(ang), rad * np.sin(ang), np.zeros(m + 1)])
    V = np.vstack([ring, [0, 0, 0], [0, 0, -1]])
    v, w = m + 1, m + 2
    F = ([[v, i, i + 1] for i in range(m)] + [[w, i + 1, i] for i in range(m)] +
         [[v, m, w], [v, w, 0]])
    return V, np.array(F)


def test_flat_fan_spanning_more_than_a_turn_is_self_intersecting():
    # (the cone below winds more than once too: the pair reported, the smallest, must be
    # two of the fan's own triangles, faces 0 to m - 1)
    with pytest.raises(ValueError, match="self-intersecting") as err:
        run(_spiral_fan(1.3))
    faces = [int(x) for x in re.search(r"faces (\d+) and (\d+)", str(err.value)).groups()]
    assert max(faces) < 9, str(err.value)


@pytest.mark.parametrize("turns", [0.45, 0.8])
def test_flat_fan_spanning_less_than_a_turn_is_valid(turns):
    V, F = _spiral_fan(turns)
    res = Ncsg(strict=True).evaluate(Union(Primitive("fan", V, F)))
    assert len(res.F) == len(F)
