"""The Menger sponge as a CSG tree (issue #16): a cube minus axis-aligned square bars whose
ends lie exactly in the cube's face planes and whose sides share planes with each other, on
an integer lattice so that shared planes are bit-identical."""
from __future__ import annotations

import itertools

import numpy as np

from csgbench.harness.tree import Difference, Primitive

from . import shapes
from .converters import in_range
from .registry import case


def bar_boxes(level: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """``(lo, hi)`` integer corners of the bars cut from the cube ``[0, 3**level]^3``.

    At step ``k`` (1..level) the cube is divided into cells of side ``s = 3**(level-k+1)``;
    through the middle third of every cell's cross-section, along each axis, runs a bar of
    side ``s / 3`` from face to face of the cube (the through-bar form of a Menger sponge:
    step 1 is the Menger cross). A through-bar removes the middle cross of every kept cell
    it passes and only empty space in the cells already removed, so the solid left is the
    Menger sponge of ``level`` steps: ``20**level`` of the ``27**level`` unit cells.
    """
    side = 3 ** level
    out = []
    for k in range(1, level + 1):
        s = 3 ** (level - k + 1)
        t = s // 3
        starts = range(0, side, s)
        for axis in range(3):
            u, v = [a for a in range(3) if a != axis]
            for a, b in itertools.product(starts, starts):
                lo, hi = [0, 0, 0], [side, side, side]
                lo[u], hi[u] = a + t, a + 2 * t
                lo[v], hi[v] = b + t, b + 2 * t
                out.append((tuple(lo), tuple(hi)))
    return out


@case("menger",
      "Issue #16: the Menger sponge, a cube of side 3^level minus axis-aligned square bars, "
      "each running from face to face of the cube (its ends in the cube's face planes), "
      "through the middle third of every cell of steps 1..level; integer coordinates, so "
      "coplanar faces are exactly coplanar. level 1: 3 bars, 2: 30, 3: 273.",
      {"level": (2, in_range(int, 1, 3), "steps of bars, 1..3")})
def menger(level: int) -> Difference:
    side = float(3 ** level)
    cube = Primitive("cube", *shapes.box((0.0, 0.0, 0.0), (side, side, side)))
    bars = [Primitive(f"bar{i}", *shapes.box(np.array(lo, float), np.array(hi, float)))
            for i, (lo, hi) in enumerate(bar_boxes(level))]
    return Difference(cube, *bars)
