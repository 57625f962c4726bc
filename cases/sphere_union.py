"""A lattice of overlapping spheres (issue #16): the n-ary union of many icospheres, each
overlapping its neighbours, the heavily overlapping kind of union a lattice structure is."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Primitive, Union

from . import shapes
from .registry import Case, CaseInstance, register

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


@register
class SphereUnion(Case):
    name = "sphere_union"
    description = ("Issue #16: the union of n icospheres (radius 0.65) on a cubic lattice "
                   "1 apart with seeded jitter and rotations: each overlaps its 6 neighbours "
                   "(216: a 6x6x6 lattice).")
    params = {
        "n": (216, int, "number of spheres, 2..1000"),
        "subdiv": (2, int, "icosphere subdivisions (faces 20 * 4^subdiv), 0..3"),
        "seed": (0, int, "seed of the jitter and rotations"),
    }

    def build(self, n: int = 216, subdiv: int = 2, seed: int = 0) -> CaseInstance:
        if not 2 <= n <= 1000:
            raise ValueError(f"sphere_union: n must be in 2..1000, got {n}")
        if not 0 <= subdiv <= 3:
            raise ValueError(f"sphere_union: subdiv must be in 0..3, got {subdiv}")
        rng = np.random.default_rng(seed)
        V0, F0 = shapes.icosphere((0.0, 0.0, 0.0), RADIUS, subdiv)
        spheres = [Primitive(f"s{i}", shapes.transform(V0, shapes.random_rotation(rng), c),
                             F0.copy())
                   for i, c in enumerate(lattice_centres(n, rng))]
        return CaseInstance(self.name, {}, Union(*spheres), self.description)
