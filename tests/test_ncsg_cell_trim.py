"""Trimming per grid cell (evaluator/src/cell_trim.hpp) changes the work, never the result.

Each scene is evaluated with cell trimming (the default) and with the per-triangle trimming
alone; the outputs must be the same oriented triangles, and on scenes with many overlapping
primitives the cells must actually kill triangles the per-triangle test keeps.
"""
from __future__ import annotations

import pytest

from csgbench.cases.registry import build_case
from csgbench.evaluator.adapter import flatten
from csgbench.harness.exact_match import same_triangles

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
