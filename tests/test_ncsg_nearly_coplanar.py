"""ncsg on nearly coplanar faces: CAD parts rotated after they were modelled.

Faces that shared a plane before a rotation are, once their corners are rounded to doubles,
nearly but not exactly coplanar: they cross along lines inside their overlap, and the sliver
between them is a sample point's whole neighbourhood. Nothing here is coplanar, so it is the
ordinary path's work; reference: CGAL Nef polyhedra (exact).
"""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.tree import Difference, Intersection, Primitive, Union

pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built")

from tests.test_ncsg_coplanar import same_result  # noqa: E402
from tests.test_ncsg_general import box, ev, nef  # noqa: E402,F401  (fixtures)


def rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    """OpenSCAD's rotate([rx, ry, rz]) (degrees): about x, then y, then z."""
    def axis(k, deg):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        i, j = [a for a in range(3) if a != k]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m
    return axis(2, rz) @ axis(1, ry) @ axis(0, rx)


def crossing_bars(R: np.ndarray, side: float, at: tuple[float, float, float]):
    """Two bars of one square section crossing at right angles (along x and along y), sharing
    their top and bottom planes before the rotation R; corners rounded once, as a CAD tool's
    export does."""
    x, y, z = at
    h = side / 2
    a = box(np.array([-55.0, y - h, z - h]), np.array([55.0, y + h, z + h]))
    b = box(np.array([x - h, -55.0, z - h]), np.array([x + h, 55.0, z + h]))
    return [Primitive(n, V @ R.T, F) for n, (V, F) in (("A", a), ("B", b))]


# OpenSCAD's example024 (a Menger sponge) turns its sponge by rotate([45, atan(1/sqrt(2)), 0])
MENGER_ROTATION = (45.0, float(np.degrees(np.arctan(1 / np.sqrt(2)))), 0.0)


def random_crossings(seed: int, n: int):
    """n crossing bar pairs: rotation angles, section side and crossing point drawn at random
    (before the fix of the rays' start, about one in forty operations came out open)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        rot = tuple(float(a) for a in np.round(rng.uniform(0, 90, 3), 1))
        at = tuple(float(a) for a in np.round(rng.uniform(-30, 30, 3), 3))
        yield crossing_bars(rotation(*rot), float(np.round(rng.uniform(1, 10), 3)), at)


@pytest.mark.parametrize("seed", range(4))
def test_rotated_crossing_bars_vs_nef(ev, nef, seed):
    for A, B in random_crossings(seed, 25):
        for tree in (Union(A, B), Intersection(A, B), Difference(A, B), Difference(B, A)):
            same_result(ev.evaluate(tree, threads=2), nef.evaluate(tree), haus=False)


def test_a_cube_minus_rotated_crossing_bars_vs_nef(ev, nef):
    R = rotation(*MENGER_ROTATION)
    A, B = crossing_bars(R, 100 / 27, (11.111, -14.815, 14.815))
    V, F = box(np.array([-50.0] * 3), np.array([50.0] * 3))
    cube = Primitive("cube", V @ R.T, F)
    tree = Difference(cube, Union(A, B))
    same_result(ev.evaluate(tree, threads=2), nef.evaluate(tree), haus=False)


def test_nearly_coplanar_predicates_are_decided_in_double_double_and_agree_with_nef(ev, nef):
    # the predicates the double filters leave open here have values near 2^-53 of their terms,
    # not exact zeros: the double-double stage (dd_ball.hpp) decides most of them, GMP and the
    # expansions the rest, and the result is Nef's
    R = rotation(*MENGER_ROTATION)
    bars = [b for at in ((11.111, -14.815, 14.815), (-3.7, 3.7, -11.1))
            for b in crossing_bars(R, 100 / 27, at)]
    V, F = box(np.array([-50.0] * 3), np.array([50.0] * 3))
    cube = Primitive("cube", V @ R.T, F)
    tree = Difference(cube, Union(Union(bars[0], bars[1]), Union(bars[2], bars[3])))
    got = ev.evaluate(tree, threads=2)
    c = got.counters
    assert c["double_double_decided"] > 0
    assert c["double_double_decided"] > c["exact_implicit"] + c["exact_orient3d"], c
    same_result(got, nef.evaluate(tree), haus=False)


# Two of the three bar sets of OpenSCAD's example024 (a level-3 Menger sponge), rotated as it
# rotates them: 146 bars whose faces pairwise nearly share planes.
ROTATED_MENGER_BARS = """
D = 100;
module menger_negative(side, maxside, level) {
  l = side / 3;
  cube([maxside * 1.1, l, l], center=true);
  if (level > 1)
    for (i = [-1:1], j = [-1:1])
      if (i || j)
        translate([0, i * l, j * l]) menger_negative(l, maxside, level - 1);
}
rotate([45, atan(1 / sqrt(2)), 0]) difference() {
  cube(D, center=true);
  for (v = [[0, 0, 0], [0, 0, 90]]) rotate(v) menger_negative(D, D, 3);
}
"""


@pytest.mark.skipif(shutil.which("openscad") is None, reason="needs the openscad program")
def test_rotated_menger_bars_give_a_closed_result(ev, tmp_path, monkeypatch):
    from csgbench.cases.registry import build_case
    monkeypatch.setenv("CSGBENCH_OPENSCAD_CACHE", str(tmp_path / "cache"))
    src = tmp_path / "rotated_menger_bars.scad"
    src.write_text(ROTATED_MENGER_BARS)
    got = ev.evaluate(build_case(f"scad:file={src}").tree, threads=2)
    rep = inspect_mesh(got.V, got.F)
    assert rep.closed and rep.oriented and rep.degenerate_faces == 0, rep
    # manifold3d gives 540975.2 for this scene (its own, inexact, arithmetic)
    assert abs(rep.volume - 540975.2) < 1.0, rep.volume
