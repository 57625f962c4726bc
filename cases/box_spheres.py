"""A box minus many random spheres (issue #16): spheres of random sizes at random places,
cutting the box's faces and each other."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Primitive

from . import shapes
from .converters import in_range
from .registry import case

HALF = 1.0                  # the box is [-HALF, HALF]^3
RADII = (0.08, 0.25)        # sphere radii, uniform


@case("box_spheres",
      "Issue #16: the box [-1, 1]^3 minus n uv spheres (12x12, 264 faces) of seeded random "
      "radii 0.08..0.25, centres uniform in [-1.1, 1.1]^3 and rotations, so some cut the box's "
      "faces and many overlap each other.",
      {"n": (200, in_range(int, 1, 2000), "number of spheres, 1..2000"),
       "seed": (0, int, "seed of the centres, radii and rotations")})
def box_spheres(n: int, seed: int) -> Difference:
    rng = np.random.default_rng(seed)
    box = Primitive("box", *shapes.box((-HALF,) * 3, (HALF,) * 3))
    V0, F0 = shapes.uv_sphere((0.0, 0.0, 0.0), 1.0, 12, 12)
    centres = rng.uniform(-1.1 * HALF, 1.1 * HALF, (n, 3))
    radii = rng.uniform(*RADII, n)
    spheres = [Primitive(f"s{i}", shapes.transform(V0, shapes.random_rotation(rng), c, r),
                         F0.copy())
               for i, (c, r) in enumerate(zip(centres, radii))]
    return Difference(box, *spheres)
