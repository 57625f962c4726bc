"""A CAD-like gear (issue #16): a disc minus N teeth gaps whose top and bottom faces lie
exactly in the disc's two cap planes, the coplanar configuration CAD scenes are made of."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Primitive

from . import shapes
from .converters import in_range
from .registry import case

THICKNESS = 0.2       # the disc spans z in [0, THICKNESS]; every gap spans exactly the same
RADIUS = 1.0
GAP_DEPTH = 0.12      # how far a gap reaches into the disc from its rim
GAP_OVERHANG = 0.05   # how far a gap reaches out beyond the rim (so its side faces cut)


def gap_prism(angle: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """The box of one gap between teeth, turned about z by ``angle``: radially from
    ``RADIUS - GAP_DEPTH`` to ``RADIUS + GAP_OVERHANG``, ``width`` wide, z from 0 to
    ``THICKNESS``. The rotation is about z only, so the z of every vertex stays exactly 0 or
    ``THICKNESS``: the gap's bottom and top are in the disc's cap planes."""
    V, F = shapes.box((RADIUS - GAP_DEPTH, -width / 2, 0.0),
                      (RADIUS + GAP_OVERHANG, width / 2, THICKNESS))
    c, s = np.cos(angle), np.sin(angle)
    xy = V[:, :2] @ np.array([[c, s], [-s, c]])
    return np.column_stack([xy, V[:, 2]]), F


@case("gear",
      "Issue #16: a gear, a disc (cylinder of radius 1, z from 0 to 0.2) minus `teeth` "
      "box-shaped gaps at its rim; every gap's top and bottom faces lie in the disc's cap "
      "planes (coplanar overlaps), so the result is a gear with `teeth` teeth; deterministic "
      "(no seed).",
      {"teeth": (40, in_range(int, 3, 400), "number of gaps (and teeth), 3..400"),
       "segments": (160, in_range(int, 3), "vertices around the disc's rim, >= 3")})
def gear(teeth: int, segments: int) -> Difference:
    disc = Primitive("disc", *shapes.cylinder((0.0, 0.0, 0.0), (0.0, 0.0, THICKNESS),
                                              RADIUS, segments))
    # half the rim's arc per gap: teeth and gaps of equal width
    width = np.pi * RADIUS / teeth
    gaps = [Primitive(f"gap{i}", *gap_prism(2.0 * np.pi * i / teeth, width))
            for i in range(teeth)]
    return Difference(disc, *gaps)
