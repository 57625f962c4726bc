"""The whole-mesh certificate of the self-intersection test (evaluator/src/validate.cpp,
star_certified): a primitive star-shaped about its centre, whose central projection is one
sheet, is valid with no pair tested. What is certified must be valid; what is not (several
sheets, faces turned away from every centre, tori) must still be tested pair by pair, and
rejected when it does intersect itself."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built; run make build")

from csgbench.cases import shapes  # noqa: E402
from csgbench.evaluator.adapter import Ncsg  # noqa: E402
from csgbench.harness.tree import Primitive, Union  # noqa: E402


def certified(*meshes, strict=False):
    """ncsg's count of primitives certified whole, for the union of ``meshes``."""
    tree = Union(*[Primitive(f"m{i}", V, F) for i, (V, F) in enumerate(meshes)])
    return Ncsg(strict=strict).evaluate(tree).counters["validate_star_certified"]


def test_spheres_boxes_cylinders_and_turned_copies_are_certified_whole():
    rng = np.random.default_rng(3)
    R = shapes.random_rotation(rng)
    meshes = [shapes.icosphere((0, 0, 0), 1.0, 3), shapes.uv_sphere((3, 0, 0), 1.0, 24, 12),
              shapes.box((5, -1, -1), (7, 1, 1)), shapes.cylinder((9, 0, -1), (9, 0, 1), 1.0, 40),
              (shapes.transform(shapes.box((-1, -1, -1), (1, 2, 3))[0], R=R, t=(0, 5, 0)),
               shapes.box()[1])]
    assert certified(*meshes) == len(meshes)


def test_a_torus_is_not_certified_and_is_valid():
    # (no centre sees every face from one side: the pairs are tested, and none meets)
    res = Ncsg(strict=True).evaluate(Union(Primitive("torus", *shapes.torus())))
    assert res.counters["validate_star_certified"] == 0
    assert len(res.F) > 0


def test_two_overlapping_spheres_in_one_mesh_are_not_certified_and_intersect():
    # every face is seen from the centre from inside, but a ray from it crosses two sheets
    V, F = shapes.concatenate([shapes.icosphere((-0.3, 0, 0), 1.0, 2),
                               shapes.icosphere((0.3, 0, 0), 1.0, 2)])
    with pytest.raises(ValueError, match="self-intersecting"):
        Ncsg(strict=True).evaluate(Union(Primitive("two", V, F)))
    res = Ncsg().evaluate(Union(Primitive("two", V, F)))
    assert res.counters["validate_star_certified"] == 0
    assert res.counters["self_intersecting_pairs"] > 0


def test_nested_shells_are_not_certified_and_are_valid():
    # two sheets around the centre (both outward) or a shell turned inside (a hollow ball):
    # no single sheet, so the pairs are tested; they never meet
    outer = shapes.icosphere((0, 0, 0), 2.0, 2)
    inner = shapes.icosphere((0, 0, 0), 1.0, 2)
    assert certified(shapes.concatenate([outer, inner])) == 0
    hollow = shapes.concatenate([outer, (inner[0], shapes.flip(inner[1]))])
    assert certified(hollow, strict=True) == 0


def test_a_sphere_with_a_vertex_pulled_through_is_not_certified_and_intersects():
    # one vertex pushed through the centre to the far side: its faces turn away from every
    # centre near the middle, and they cross the other side of the sphere
    V, F = shapes.icosphere((0, 0, 0), 1.0, 2)
    V = V.copy()
    V[0] = -1.5 * V[0]
    with pytest.raises(ValueError, match="self-intersecting"):
        Ncsg(strict=True).evaluate(Union(Primitive("pulled", V, F)))
    res = Ncsg().evaluate(Union(Primitive("pulled", V, F)))
    assert res.counters["validate_star_certified"] == 0


def test_a_spiky_star_shaped_mesh_is_certified_and_accepted():
    # every other vertex of a sphere pushed out along its ray from the centre: not convex,
    # but each vertex stays on its ray, so the mesh is still one sheet about the centre
    V, F = shapes.icosphere((0, 0, 0), 1.0, 2)
    V = V * np.where(np.arange(len(V)) % 2 == 0, 1.0, 1.6)[:, None]
    res = Ncsg(strict=True).evaluate(Union(Primitive("spiky", V, F),
                                           Primitive("box", *shapes.box((0.5, 0.5, 0.5), (2, 2, 2)))))
    assert res.counters["validate_star_certified"] == 2
    assert res.counters["self_intersecting_pairs"] == 0
