"""Barki et al. 2015, Table 1: Booleans of two real models scaled to one size and overlapped."""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Intersection, Primitive, Union

from . import shapes
from .converters import choice, in_range
from .models import SHAPES, normalize, operand_mesh
from .registry import built, case

OPS = {"union": Union, "intersection": Intersection, "difference": Difference}


def place_pair(Va: np.ndarray, Vb: np.ndarray, rng: np.random.Generator, offset: float = 0.05,
               size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Both vertex sets scaled to bounding-box diagonal ``size`` and centred at the origin;
    then ``Vb`` rotated by a random rotation about its centre and moved by ``offset * size``
    in a random direction (both drawn from ``rng``)."""
    R = shapes.random_rotation(rng)
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    return normalize(Va, size), shapes.transform(normalize(Vb, size), R, offset * size * d)


@case("pair",
      "Barki 2015 Table 1 (Horse ∪ Cow...): models a and b each scaled to a bounding-box "
      "diagonal of `size` and centred at the origin; b rotated (seeded) about its centre and "
      "moved by `offset` times the size in a seeded direction, so the two overlap substantially "
      "without coinciding. An inside-out model (horse.ply) is flipped first, with a warning. "
      "The defaults are two clean models; horse.ply and cow.obj self-intersect (4 and 81 face "
      "pairs): ncsg and libigl-nary take each as the solid where its winding number is "
      "positive, ncsg-strict and the other exact evaluators refuse them.",
      {"a": ("cheburashka", str, f"first model (file or stem) or shape: {', '.join(SHAPES)}"),
       "b": ("fandisk", str, "second model or shape"),
       "op": ("union", choice(*OPS), "union, intersection or difference (a - b)"),
       "seed": (0, int, "seed of b's rotation and offset direction"),
       "offset": (0.05, float, "distance between the two centres, as a fraction of size"),
       "size": (1.0, float, "bounding-box diagonal of both models, > 0"),
       "subdiv": (0, in_range(int, 0, 3),
                  "midpoint subdivisions of both models (each one: 4x the faces), 0..3")})
def pair(a: str, b: str, op: str, seed: int, offset: float, size: float, subdiv: int):
    if not size > 0:
        raise ValueError("pair: size must be > 0")
    Va, Fa, wa = operand_mesh(a)
    Vb, Fb, wb = operand_mesh(b)
    if subdiv:
        from .subdivide import subdivide_midpoint
        Va, Fa = subdivide_midpoint(Va, Fa, subdiv)
        Vb, Fb = subdivide_midpoint(Vb, Fb, subdiv)
    Va, Vb = place_pair(Va, Vb, np.random.default_rng(seed), offset, size)
    # names: the model names if they differ, else a and b
    na, nb = ("a", "b") if a == b else (a, b)
    return built(OPS[op](Primitive(na, Va, Fa), Primitive(nb, Vb, Fb)), wa + wb)
