"""A large scanned model with a few cuts (issue #16): the model minus a few spheres centred
on its surface, the kind of edit a user makes to a scan."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Primitive

from . import shapes
from .models import normalize, operand_mesh
from .converters import in_range
from .registry import built, case

CUT_RADIUS = 0.06   # of the model's bounding-box diagonal (normalized to 1)


@case("scan_cuts",
      "Issue #16: a large model scaled to a bounding-box diagonal of 1, minus `cuts` "
      "icospheres (1,280 faces, radius 0.06) centred on seeded vertices of the model, so each "
      "cuts its surface. The default is the largest clean model of ../shared/models "
      "(cheburashka, 13K faces) after `subdiv` midpoint subdivisions (1: 53K faces, 2: 213K); "
      "the larger horse.ply (97K) self-intersects, which only ncsg and libigl-nary take. "
      "Skipped when the model is missing.",
      {"model": ("cheburashka", str, "model file or stem"),
       "cuts": (3, in_range(int, 1, 50), "number of spheres cut out, 1..50"),
       "subdiv": (1, in_range(int, 0, 2),
                  "midpoint subdivisions of the model (each: 4x the faces), 0..2"),
       "seed": (0, int, "seed of the vertices the spheres are centred on")})
def scan_cuts(model: str, cuts: int, subdiv: int, seed: int):
    V, F, warnings = operand_mesh(model)     # raises Skip when the model is missing
    if subdiv:
        from .subdivide import subdivide_midpoint
        V, F = subdivide_midpoint(V, F, subdiv)
    V = normalize(V, 1.0)
    rng = np.random.default_rng(seed)
    Vs, Fs = shapes.icosphere((0.0, 0.0, 0.0), CUT_RADIUS, 3)
    centres = V[rng.choice(len(V), size=cuts, replace=False)]
    spheres = [Primitive(f"cut{i}", shapes.transform(Vs, shapes.random_rotation(rng), c),
                         Fs.copy())
               for i, c in enumerate(centres)]
    return built(Difference(Primitive(model, V, F), *spheres), warnings)
