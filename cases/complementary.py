"""Barki et al. 2015, §6.2 and Table 3 (complement laws): P with its complement."""
from __future__ import annotations

from csgbench.harness.tree import Complement, Intersection, Primitive, Union

from .converters import choice
from .models import SHAPES, operand_mesh
from .shapes import reordered
from .registry import built, case


@case("complementary",
      "Barki 2015 complement laws: P ∪ ~P_copy (all of space) or P ∩ ~P_copy (empty), P_copy "
      "a separate primitive with P's triangles in another order (an equivalent operand, so "
      "~P_copy is a complementary one). model is a file of the models folder or a generated "
      f"shape ({', '.join(SHAPES)}).",
      {"model": ("spot", str, f"model name (file or stem) or shape: {', '.join(SHAPES)}"),
       "op": ("union", choice("union", "intersection"),
              "union (result: all of space) or intersection (result: empty)")})
def complementary(model: str, op: str):
    V, F, warnings = operand_mesh(model)
    p = Primitive("P", V, F)
    q = Complement(Primitive("P_copy", *reordered(V, F)))
    return built(Union(p, q) if op == "union" else Intersection(p, q), warnings)
