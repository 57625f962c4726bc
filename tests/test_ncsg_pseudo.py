"""Pseudo-intersections known before tessellating (evaluator README "Pseudo-intersections"):
segments lying where the membership does not depend on a face's primitive (the grid's killed
cells, cell_trim.hpp) are not inserted in that face, and the labels of their primitives are
treated as unknown beyond them (classify.cpp). This changes the work, never the result.

Each scene is evaluated with the grid (the default) and without it (cell_trim=False: every
segment inserted, per-triangle trimming only); the outputs must be the same oriented triangles,
and the grid must leave segments out and make fewer sub-triangles.
"""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.cases.registry import build_case
from csgbench.cases.shapes import icosphere
from csgbench.evaluator.adapter import flatten
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.tree import Difference, Intersection, Primitive, Union

_ncsg = pytest.importorskip("csgbench.evaluator._ncsg")


def _rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q


def _cone(rng, n=48, height=3.0, radius=0.6):
    """A closed cone of n sliver faces from the apex to the rim (plus a fan base), with a
    random axis through about the origin: the slivers of QuickCSG's knots42 scenes."""
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, 1)
    rim = np.c_[radius * np.cos(ang), radius * np.sin(ang), np.zeros(n)]
    V = np.vstack([rim, [[0, 0, height]], [[0, 0, 0]]])
    V[:, 2] -= 0.4 * height
    F = [[i, (i + 1) % n, n] for i in range(n)] + [[(i + 1) % n, i, n + 1] for i in range(n)]
    V = V @ _rotation(rng).T + rng.uniform(-0.05, 0.05, 3)
    return V, np.array(F, dtype=np.int64)


def _cones(k, seed):
    rng = np.random.default_rng(seed)
    return [Primitive(f"cone{i}", *_cone(rng)) for i in range(k)]


def _spheres(k, radius, seed):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(k):
        for j in range(k):
            for l in range(k):
                V, F = icosphere((0, 0, 0), radius, 2)
                V = V @ _rotation(rng).T + np.array([i, j, l], float) + rng.uniform(-0.05, 0.05, 3)
                out.append(Primitive(f"s{i}{j}{l}", V, F))
    return out


def _trees():
    c = _cones(6, 1)
    s = _spheres(3, 0.8, 2)
    return {
        "cones_intersection": Intersection(c),
        "cones_union": Union(_cones(5, 3)),
        "cones_difference": Difference([Intersection(c[:4]), c[4], c[5]]),
        "spheres_union": Union(s),
        "spheres_nested": Difference([Union(s[:14]), Intersection(s[10:20]), s[25]]),
    }


TREES = _trees()


def _evaluate(tree, cell_trim, threads=2):
    flat = flatten(tree)
    return _ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=threads,
                          cell_trim=cell_trim)


def _untrimmed(tree, threads=2):
    """No trimming at all: every pair of overlapping boxes tested, every segment inserted."""
    flat = flatten(tree)
    return _ncsg.evaluate(flat.V, flat.F, flat.names, flat.ops, threads=threads, trim=False)


def _same(a, b):
    same, why = same_triangles(a["V"], a["F"], b["V"], b["F"])
    assert same, why
    assert a["unbounded"] == b["unbounded"]


def _trimmed_is(tree, reference):
    """The grid-trimmed evaluation (ordinary path) gives the reference's triangles."""
    trimmed = _evaluate(tree, True)
    assert trimmed["counters"]["general_path"] == 0
    _same(trimmed, reference)
    return trimmed


@pytest.mark.parametrize("name", sorted(TREES))
def test_leaving_pseudo_intersections_out_keeps_the_output(name):
    _trimmed_is(TREES[name], _evaluate(TREES[name], False))


@pytest.mark.parametrize("name", ["cones_intersection", "spheres_union"])
def test_pseudo_intersections_are_left_out(name):
    grid = _evaluate(TREES[name], True)["counters"]
    plain = _untrimmed(TREES[name])["counters"]
    assert grid["dropped_segments"] > 0
    assert plain["dropped_segments"] == 0
    assert grid["sub_triangles"] < plain["sub_triangles"]


@pytest.mark.parametrize("spec", ["ring_spheres:n=150,op=difference,seed=3",
                                  "ring_spheres:n=60,op=alternate,run=2"])
def test_ring_leaves_pseudo_intersections_out(spec):
    tree = build_case(spec).tree
    grid = _evaluate(tree, True)
    plain = _evaluate(tree, False)
    assert grid["counters"]["dropped_segments"] > 0
    _same(grid, plain)


def test_one_and_two_threads_agree():
    one = _evaluate(TREES["cones_intersection"], True, threads=1)
    two = _evaluate(TREES["cones_intersection"], True, threads=2)
    assert one["counters"]["dropped_segments"] == two["counters"]["dropped_segments"]
    assert (one["V"] == two["V"]).all() and (one["F"] == two["F"]).all()


# Pairs of faces whose possible meeting lies where neither primitive matters are not tested at
# all (relevance boxes from the tree, live boxes from the grid: KillGrid::pair_needed); the
# faces still split shared edges at the same points and the classification treats those
# primitives as unknown beyond the live boxes. Untrimmed evaluation (trim=False: every pair of
# overlapping boxes tested, every segment inserted) is the reference.
def _far_cones(k, seed, length=6.0):
    """Long slivered cones in all directions through about the origin: their n-ary
    intersection lies in a small part of each cone (knots42's cones from 31 views)."""
    rng = np.random.default_rng(seed)
    return [Primitive(f"cone{i}", *_cone(rng, height=length, radius=0.5)) for i in range(k)]


UNTESTED = {
    "far_cones_intersection": Intersection(_far_cones(7, 4)),
    "far_cones_difference": Difference([Intersection(_far_cones(5, 5)), *_far_cones(2, 6)]),
    "cones_intersection": TREES["cones_intersection"],
    "spheres_nested": TREES["spheres_nested"],
}


@pytest.mark.parametrize("name", sorted(UNTESTED))
def test_untested_pairs_keep_the_output(name):
    _trimmed_is(UNTESTED[name], _untrimmed(UNTESTED[name]))


@pytest.mark.parametrize("name", ["far_cones_intersection", "far_cones_difference"])
def test_far_parts_of_an_intersection_are_not_tested(name):
    narrowed = _evaluate(UNTESTED[name], True)["counters"]
    plain = _untrimmed(UNTESTED[name])["counters"]
    # triangles wholly outside their primitive's relevance box are dead, the rest's far
    # pairs are not tested: fewer pairs, fewer sub-triangles
    assert narrowed["relevance_dead"] > 0
    assert narrowed["candidate_pairs"] < plain["candidate_pairs"]
    assert narrowed["sub_triangles"] < plain["sub_triangles"]
    assert narrowed["output_triangles"] == plain["output_triangles"]


def test_far_cones_agree_with_libigl_nary():
    from csgbench.harness.mesh import inspect_mesh
    from csgbench.harness.registry import get_evaluator
    ev = get_evaluator("libigl-nary")
    try:
        ev.check_available()
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"libigl-nary unavailable: {exc}")
    tree = UNTESTED["far_cones_intersection"]
    got = _evaluate(tree, True)
    rep = inspect_mesh(got["V"], got["F"])
    assert rep.closed and rep.oriented
    want = inspect_mesh(*(lambda r: (r.V, r.F))(ev.evaluate(tree)))
    assert rep.volume == pytest.approx(want.volume, rel=1e-9)
