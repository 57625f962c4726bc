"""Trimming per grid cell (evaluator/src/cell_trim.hpp) changes the work, never the result.

Each scene is evaluated with cell trimming (the default) and with the per-triangle trimming
alone; the outputs must be the same oriented triangles, and on scenes with many overlapping
primitives the cells must actually kill triangles the per-triangle test keeps.
"""
from __future__ import annotations

import pytest

from csgbench.cases import shapes
from csgbench.cases.registry import build_case
from csgbench.evaluator.adapter import flatten
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.tree import Primitive, Union

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg")

SCENES = [
    "ring_spheres:n=40,op=difference",
    "ring_spheres:n=40,op=union",
    "ring_spheres:n=40,op=intersection",
    "ring_spheres:n=40,op=alternate,run=2",
    "ring_spheres:n=150,op=difference,seed=3",
    "bigcylinder:n=28",
    "cube_sphere_sphere",
]


def _evaluate(spec, cell_trim, threads=2):
    flat = flatten(build_case(spec).tree)
    return _ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=threads,
                          cell_trim=cell_trim)


@pytest.mark.parametrize("spec", SCENES)
def test_cell_trimming_keeps_the_output(spec):
    per_cell = _evaluate(spec, True)
    per_triangle = _evaluate(spec, False)
    same, why = same_triangles(per_cell["V"], per_cell["F"], per_triangle["V"], per_triangle["F"])
    assert same, why
    assert per_cell["unbounded"] == per_triangle["unbounded"]


@pytest.mark.parametrize("spec", ["ring_spheres:n=150,op=difference,seed=3",
                                  "ring_spheres:n=40,op=union"])
def test_cell_trimming_kills_more_than_per_triangle(spec):
    per_cell = _evaluate(spec, True)["counters"]
    per_triangle = _evaluate(spec, False)["counters"]
    assert per_cell["cell_trim_cells"] > 0
    assert per_cell["dead_triangles"] > per_triangle["dead_triangles"]
    assert per_cell["candidate_pairs"] < per_triangle["candidate_pairs"]


def test_cell_trimming_is_the_same_for_one_and_two_threads():
    one = _evaluate("ring_spheres:n=150,op=difference,seed=3", True, threads=1)
    two = _evaluate("ring_spheres:n=150,op=difference,seed=3", True, threads=2)
    assert one["counters"]["dead_triangles"] == two["counters"]["dead_triangles"]
    assert (one["V"] == two["V"]).all() and (one["F"] == two["F"]).all()


@pytest.mark.parametrize("spec", ["ring_spheres:n=40,op=union", "bigcylinder:n=28"])
def test_octree_path_trims_per_cell_too(spec):
    flat = flatten(build_case(spec).tree)
    bvh = _ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=2)
    octree = _ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=2, octree=True)
    assert octree["counters"]["cell_trim_cells"] > 0
    same, why = same_triangles(bvh["V"], bvh["F"], octree["V"], octree["F"])
    assert same, why


# ------------------------------------------- slivers: rows of cells narrowed by the edges
# Prisms whose caps are fans from one rim vertex (as OpenSCAD makes them): long slivers
# whose boxes the grid covers with many cells they do not meet. Cell trimming skips those
# cells (EdgeFilter in cell_trim.cpp), which must never drop a cell a sliver does meet.

def _rim_fan_prism(n, r, h, rot, shift):
    import numpy as np
    a = 2 * np.pi * np.arange(n) / n
    ring = np.column_stack([r * np.cos(a), r * np.sin(a)])
    V = np.vstack([np.column_stack([ring, np.zeros(n)]), np.column_stack([ring, np.full(n, h)])])
    b, t = np.arange(n), n + np.arange(n)
    F = [[b[i], b[(i + 1) % n], t[(i + 1) % n]] for i in range(n)]
    F += [[b[i], t[(i + 1) % n], t[i]] for i in range(n)]
    F += [[b[0], b[i + 1], b[i]] for i in range(1, n - 1)]
    F += [[t[0], t[i], t[i + 1]] for i in range(1, n - 1)]
    return V @ rot.T + shift, np.array(F)


def _rotation(rng):
    import numpy as np
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("kind", ["union", "difference", "intersection"])
def test_cell_trimming_keeps_the_output_of_sliver_fans(kind):
    import numpy as np
    from csgbench.harness.tree import Difference, Intersection, Primitive, Union
    rng = np.random.default_rng(5)
    prisms = [Primitive(f"p{i}", *_rim_fan_prism(64, 1.0, 0.4, _rotation(rng), rng.uniform(-0.6, 0.6, 3)))
              for i in range(6)]
    if kind == "union":
        tree = Union(*prisms)
    elif kind == "difference":
        tree = Difference(prisms[0], Union(*prisms[1:]))
    else:
        tree = Union(*(Intersection(prisms[i], prisms[i + 1]) for i in range(0, 6, 2)))
    flat = flatten(tree)
    per_cell, per_triangle = (_ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=2,
                                             cell_trim=c) for c in (True, False))
    same, why = same_triangles(per_cell["V"], per_cell["F"], per_triangle["V"], per_triangle["F"])
    assert same, why
    assert per_cell["counters"]["cell_trim_cells"] > 0


def test_no_grid_is_laid_where_few_triangle_pairs_meet():
    # two spheres apart, and a sphere with a small box just over its surface: fewer pairs of
    # overlapping triangle boxes than a quarter of the triangles, so the grid's cost could not
    # pay off; the output is the per-triangle trimming's, the same triangles
    a = Primitive("a", *shapes.icosphere((0, 0, 0), 1.0, 3))
    b = Primitive("b", *shapes.icosphere((3, 0, 0), 1.0, 3))
    c = Primitive("c", *shapes.box((0.9, -0.05, -0.05), (1.2, 0.05, 0.05)))
    for second in (b, c):
        flat = flatten(Union(a, second))
        args = (flat.V, flat.F, flat.names, flat.ops)
        grid = _ncsg.evaluate(*args, threads=2)
        none = _ncsg.evaluate(*args, threads=2, cell_trim=False)
        assert grid["counters"]["cell_trim_cells"] == 0
        assert len(grid["F"]) >= 1280
        same, why = same_triangles(grid["V"], grid["F"], none["V"], none["F"])
        assert same, why
