"""Barki et al. 2015, §6.2 and Table 2: equivalent operands, P ∩ P and P ∪ P."""
from __future__ import annotations

from csgbench.harness.tree import Intersection, Primitive, Union

from .converters import choice, in_range
from .models import SHAPES, operand_mesh
from .shapes import reordered
from .registry import built, case


# has_exact_result: P itself, so runs are checked triangle for triangle
@case("equivalent",
      "Barki 2015 Table 2: P ∩ P or P ∪ P with two separate primitives P and P_copy, an "
      "equivalent operand: P's triangles in another order (vertices and faces shuffled, "
      "corners rotated), so every evaluator gets two primitives and must find the coincidence "
      "itself; the result is P itself. model is a file of the models folder or a generated "
      f"shape ({', '.join(SHAPES)}).",
      {"model": ("spot", str, f"model name (file or stem) or shape: {', '.join(SHAPES)}"),
       "op": ("intersection", choice("intersection", "union"), "intersection or union"),
       "subdiv": (0, in_range(int, 0, 3),
                  "midpoint subdivisions of the model (each one: 4x the faces), 0..3")},
      has_exact_result=True)
def equivalent(model: str, op: str, subdiv: int):
    V, F, warnings = operand_mesh(model)
    if subdiv:
        from .subdivide import subdivide_midpoint
        V, F = subdivide_midpoint(V, F, subdiv)
    p = Primitive("P", V, F)
    q = Primitive("P_copy", *reordered(V, F))
    tree = Intersection(p, q) if op == "intersection" else Union(p, q)
    return built(tree, warnings, exact_result=(V, F))
