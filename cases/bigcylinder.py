"""Sheng et al. 2018, Fig. 14(d): a big cylinder minus n small cylinders drilled through it."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Primitive

from . import shapes
from .registry import case

BIG_R, BIG_H = 1.0, 2.0                 # big cylinder: radius, height (z from -1 to 1)
DRILL_OVERHANG = 0.2                    # small cylinders stick out of both caps by this much
#: rings of drill holes: (distance from the axis, holes that fit on it)
HOLE_RINGS = ((0.0, 1), (0.25, 6), (0.5, 12), (0.75, 18))
MAX_N = sum(c for _, c in HOLE_RINGS)


def small_resolution(i: int) -> tuple[int, int]:
    """``(segments, bands)`` of small cylinder ``i``: 20 segments and 29 bands (1,200 faces),
    every third one 27 bands (1,120), every 14th 19 bands (800)."""
    if i % 14 == 0:
        return 20, 19
    if i % 3 == 2:
        return 20, 27
    return 20, 29


def hole_layout(n: int) -> np.ndarray:
    """``n`` by 3 ``(x, y, radius)`` of the drill holes: rings filled from the axis outwards,
    the holes of a ring evenly spread (rings rotated against each other), radii between 0.06
    and 0.08 so no two holes touch (gaps of at least 0.09) nor reach the big cylinder's wall."""
    if not 1 <= n <= MAX_N:
        raise ValueError(f"bigcylinder: n must be in 1..{MAX_N}, got {n}")
    out, left = [], n
    for ring, (dist, cap) in enumerate(HOLE_RINGS):
        m = min(cap, left)
        left -= m
        for j in range(m):
            a = 2.0 * np.pi * (j + 0.5 * ring + 0.1) / m
            out.append((dist * np.cos(a), dist * np.sin(a)))
        if left == 0:
            break
    radius = 0.06 + 0.02 * np.mod(np.arange(n) * 0.618034, 1.0)
    return np.column_stack([np.array(out), radius])


@case("bigcylinder",
      "Sheng 2018 Fig. 14(d): BigCylinder - n SmallCylinders. A 2,400-face cylinder (100 "
      "segments, 11 bands, fan caps) minus n parallel cylinders of 800..1,200 faces drilled "
      "through it, sticking out of both caps, touching neither each other nor the outer wall "
      "(about 34.6K faces at n=28).",
      {"n": (28, int, f"number of small cylinders, 1..{MAX_N}")})
def bigcylinder(n: int) -> Difference:
    half = 0.5 * BIG_H
    big = Primitive("big", *shapes.cylinder((0.0, 0.0, -half), (0.0, 0.0, half), BIG_R,
                                            100, 11))
    smalls = []
    z = half + DRILL_OVERHANG
    for i, (x, y, r) in enumerate(hole_layout(n)):
        seg, bands = small_resolution(i)
        V, F = shapes.cylinder((x, y, -z), (x, y, z), r, seg, bands, phase=0.37 + 0.11 * i)
        smalls.append(Primitive(f"c{i}", V, F))
    return Difference(big, *smalls)
