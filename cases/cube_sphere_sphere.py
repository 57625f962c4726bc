"""Sheng et al. 2018, Fig. 16 and Table 3: Cube ∪ Sphere1 ∩ Sphere2."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Intersection, Primitive, Union

from . import shapes
from .registry import Case, CaseInstance, register


@register
class CubeSphereSphere(Case):
    name = "cube_sphere_sphere"
    description = ("Sheng 2018 Fig. 16/Table 3: Cube ∪ Sphere1 ∩ Sphere2, read with the usual "
                   "precedence (∩ before ∪) as cube + (sphere1 * sphere2): the lens of two "
                   "unit spheres, crossing a corner of the cube [-1,1]^3, united with the cube. "
                   "Spheres are latitude-longitude (2*res slices, res stacks) and rotated (seeded) "
                   "so their poles align with nothing.")
    params = {
        "res": (24, int, "sphere resolution: 2*res slices by res stacks, 4*res*(res-1) faces "
                "each (24: 2,208)"),
        "seed": (0, int, "seed of the spheres' rotations"),
    }

    def build(self, res: int = 24, seed: int = 0) -> CaseInstance:
        if res < 3:
            raise ValueError(f"cube_sphere_sphere: res must be >= 3, got {res}")
        rng = np.random.default_rng(seed)
        cube = Primitive("cube", *shapes.box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)))
        V0, F0 = shapes.uv_sphere((0.0, 0.0, 0.0), 1.0, 2 * res, res)
        s1 = Primitive("sphere1", shapes.transform(V0, shapes.random_rotation(rng),
                                                   (0.55, 0.5, 0.45)), F0.copy())
        s2 = Primitive("sphere2", shapes.transform(V0, shapes.random_rotation(rng),
                                                   (1.25, 1.15, 1.05)), F0.copy())
        return CaseInstance(self.name, {}, Union(cube, Intersection(s1, s2)), self.description)
