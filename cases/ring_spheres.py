"""Sheng et al. 2018, Fig. 14(a) and Table 2: a ring and n spheres along its core circle."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Intersection, Primitive, Union

from . import shapes
from .converters import choice, in_range
from .registry import case

RING_R = 1.0          # core circle radius
TUBE_R = 0.25         # tube radius
SPHERE_R = 0.3        # > TUBE_R
OFFSET = (0.36, 0.44)  # distance of a sphere centre from the core circle: > SPHERE_R, so the
#                       core survives every sphere, and < SPHERE_R + TUBE_R, so each sphere
#                       bites 0.11..0.19 deep into the tube
PER_COLUMN = 5        # spheres around the tube in one column
OPS = ("difference", "union", "intersection", "alternate")
MAX_DEPTH = 400       # csgbench.harness.tree walks trees recursively: keep alternate chains shallower


def sphere_centers(n: int, rng: np.random.Generator, columns: int = 24) -> np.ndarray:
    """Centres of ``n`` spheres along the core circle.

    The spheres come in columns of :data:`PER_COLUMN` around the tube (72 degrees apart, the
    column turned by a golden-ratio fraction of that from the previous one so no rows form);
    columns are ``360 / columns`` degrees apart around the ring while ``n`` fits in
    ``columns`` of them (a partial ring), else ``360 / ceil(n / PER_COLUMN)`` degrees apart
    (the whole ring, denser). Seeded jitter: 10 % of the column step along the ring, 3 degrees
    around the tube, and the distance from the core in :data:`OFFSET`. Each sphere contains
    part of the tube surface but not the core circle, and overlaps its neighbours in its column
    and in the next columns (centres at most ~0.55 apart, less than two radii, for
    ``columns >= 20``).

    Returns
    -------
    C : n by 3 float64
    """
    k = np.arange(n)
    col, row = k // PER_COLUMN, k % PER_COLUMN
    step = 2.0 * np.pi / max(-(-n // PER_COLUMN), columns)
    u = step * (col + rng.uniform(-0.1, 0.1, n))
    golden = (np.sqrt(5.0) - 1.0) / 2.0
    psi = 2.0 * np.pi * (row + np.mod(col * golden, 1.0)) / PER_COLUMN
    psi = psi + np.radians(rng.uniform(-3.0, 3.0, n))
    d = rng.uniform(*OFFSET, n)
    rho = RING_R + d * np.cos(psi)
    return np.stack([rho * np.cos(u), rho * np.sin(u), d * np.sin(psi)], axis=1)


@case("ring_spheres",
      "Sheng 2018 Fig. 14(a)/Tables 1-2: a 40x20 torus ring (1,600 faces) and n 180-face "
      "spheres (radius 0.3 > tube radius 0.25) along its core circle, in columns of 5 around "
      "the tube, centres 0.36..0.44 off the core: each sphere bites into the ring surface "
      "without reaching the core and overlaps its neighbours; seeded jitter and rotations "
      "avoid coincident configurations.",
      {"n": (200, in_range(int, 1, 800), "number of spheres, 1..800 (Table 1 uses 200 and 800)"),
       "op": ("difference", choice(*OPS),
              "difference: ring - s0 - s1 ...; union: ring + s0 + ...; intersection: "
              "ring * (s0 + s1 + ...); alternate: ((ring + s0) - s1) + s2 ..."),
       "run": (1, in_range(int, 1), "alternate only: spheres per run, runs alternately added "
               "and subtracted (run=2: ring + s0 + s1 - s2 - s3 + ...); the chain is n/run "
               f"deep, at most {MAX_DEPTH}"),
       "seed": (0, int, "seed of the jitter, offsets and rotations"),
       # fewer than 20 columns would leave neighbouring spheres apart
       "columns": (24, in_range(int, 20, 800), f"columns of {PER_COLUMN} spheres per full ring "
                   "while they fit (20..800); more spheres make denser columns around the "
                   "whole ring")})
def ring_spheres(n: int, op: str, run: int, seed: int, columns: int):
    depth = -(-n // run)
    if op == "alternate" and depth > MAX_DEPTH:
        raise ValueError(f"ring_spheres: an alternate chain of {n} spheres in runs of {run} "
                         f"is {depth} deep, more than {MAX_DEPTH}; use run="
                         f"{-(-n // MAX_DEPTH)} or more")
    rng = np.random.default_rng(seed)
    ring = Primitive("ring", *shapes.torus((0.0, 0.0, 0.0), RING_R, TUBE_R, 40, 20))
    V0, F0 = shapes.uv_sphere((0.0, 0.0, 0.0), SPHERE_R, 10, 10)
    spheres = []
    for i, c in enumerate(sphere_centers(n, rng, columns)):
        R = shapes.random_rotation(rng)
        spheres.append(Primitive(f"s{i}", shapes.transform(V0, R, c), F0.copy()))
    if op == "difference":
        return Difference(ring, *spheres)
    if op == "union":
        return Union(ring, *spheres)
    if op == "intersection":
        return Intersection(ring, Union(*spheres))
    tree = ring   # alternate: a left-deep chain, as the text form ring + s0 - s1 + s2 ... reads
    for j in range(0, n, run):
        tree = (Union if (j // run) % 2 == 0 else Difference)(tree, *spheres[j:j + run])
    return tree
