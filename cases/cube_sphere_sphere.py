"""Sheng et al. 2018, Fig. 16 and Table 3: Cube ∪ Sphere1 ∩ Sphere2."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Intersection, Primitive, Union

from . import shapes
from .converters import in_range
from .registry import case


@case("cube_sphere_sphere",
      "Sheng 2018 Fig. 16/Table 3: Cube ∪ Sphere1 ∩ Sphere2, read with the usual precedence "
      "(∩ before ∪) as cube + (sphere1 * sphere2): the lens of two unit spheres, crossing a "
      "corner of the cube [-1,1]^3, united with the cube. Spheres are latitude-longitude "
      "(2*res slices, res stacks) and rotated (seeded) so their poles align with nothing.",
      {"res": (24, in_range(int, 3), "sphere resolution (>= 3): 2*res slices by res stacks, "
               "4*res*(res-1) faces each (24: 2,208)"),
       "seed": (0, int, "seed of the spheres' rotations")})
def cube_sphere_sphere(res: int, seed: int) -> Union:
    rng = np.random.default_rng(seed)
    cube = Primitive("cube", *shapes.box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)))
    V0, F0 = shapes.uv_sphere((0.0, 0.0, 0.0), 1.0, 2 * res, res)
    s1 = Primitive("sphere1", shapes.transform(V0, shapes.random_rotation(rng),
                                               (0.55, 0.5, 0.45)), F0.copy())
    s2 = Primitive("sphere2", shapes.transform(V0, shapes.random_rotation(rng),
                                               (1.25, 1.15, 1.05)), F0.copy())
    return Union(cube, Intersection(s1, s2))
