"""A lattice of overlapping spheres (issue #16): the n-ary union of many icospheres, each
overlapping its neighbours, the heavily overlapping kind of union a lattice structure is."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Primitive, Union

from . import shapes
from .converters import in_range
from .registry import case

SPACING = 1.0
RADIUS = 0.65   # > SPACING / 2: lattice neighbours overlap (diagonal ones only by jitter)
JITTER = 0.08   # of SPACING, so no two spheres are placed symmetrically


def lattice_centres(n: int, rng: np.random.Generator) -> np.ndarray:
    """The first ``n`` points of a cubic lattice ``ceil(n^(1/3))`` on a side, ``SPACING``
    apart, each moved by a seeded jitter of up to ``JITTER * SPACING`` per axis."""
    k = int(np.ceil(round(n ** (1.0 / 3.0), 9)))
    while k ** 3 < n:
        k += 1
    idx = np.arange(n)
    grid = np.stack([idx % k, (idx // k) % k, idx // (k * k)], axis=1).astype(float)
    return SPACING * (grid + rng.uniform(-JITTER, JITTER, grid.shape))


@case("sphere_union",
      "Issue #16: the union of n icospheres (radius 0.65) on a cubic lattice 1 apart with "
      "seeded jitter and rotations: each overlaps its 6 neighbours (216: a 6x6x6 lattice).",
      {"n": (216, in_range(int, 2, 1000), "number of spheres, 2..1000"),
       "subdiv": (2, in_range(int, 0, 3), "icosphere subdivisions (faces 20 * 4^subdiv), 0..3"),
       "seed": (0, int, "seed of the jitter and rotations")})
def sphere_union(n: int, subdiv: int, seed: int) -> Union:
    rng = np.random.default_rng(seed)
    V0, F0 = shapes.icosphere((0.0, 0.0, 0.0), RADIUS, subdiv)
    spheres = [Primitive(f"s{i}", shapes.transform(V0, shapes.random_rotation(rng), c),
                         F0.copy())
               for i, c in enumerate(lattice_centres(n, rng))]
    return Union(*spheres)
