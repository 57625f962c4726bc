"""The scene generators of the perf suite (issue #16): valid primitives, deterministic by
seed, and the geometry each claims (coplanar faces where it says so)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from csgbench.cases import Skip, build_case
from csgbench.cases.gear import THICKNESS
from csgbench.cases.menger import bar_boxes
from csgbench.cases.models import models_dir
from csgbench.cases.sphere_union import RADIUS, SPACING
from csgbench.harness.tree import primitives

from .test_cases import assert_valid_primitive

SMALL = ["gear:teeth=6,segments=24", "menger:level=1", "menger:level=2",
         "sphere_union:n=8,subdiv=1", "box_spheres:n=5"]
SEEDED = ["sphere_union:n=8,subdiv=1", "box_spheres:n=5"]
HAVE_CHEBURASHKA = (models_dir() / "cheburashka.obj").is_file()


@pytest.mark.parametrize("spec", SMALL)
def test_every_primitive_is_closed_oriented_and_manifold(spec):
    prims = primitives(build_case(spec).tree)
    assert len(prims) > 1
    for p in prims:
        assert_valid_primitive(p)


@pytest.mark.parametrize("spec", SMALL)
def test_a_spec_builds_the_same_scene_every_time(spec):
    assert build_case(spec).tree == build_case(spec).tree


@pytest.mark.parametrize("spec", SEEDED)
def test_the_seed_changes_the_scene(spec):
    assert build_case(spec + ",seed=1").tree != build_case(spec + ",seed=2").tree


def test_gear_gaps_lie_exactly_in_the_disc_cap_planes():
    disc, *gaps = primitives(build_case("gear:teeth=12").tree)
    assert len(gaps) == 12
    assert set(np.unique(disc.V[:, 2])) == {0.0, THICKNESS}
    r_disc = np.hypot(disc.V[:, 0], disc.V[:, 1]).max()
    for g in gaps:
        # bit-identical z: each gap's bottom and top faces are in the disc's cap planes
        assert set(np.unique(g.V[:, 2])) == {0.0, THICKNESS}, g.name
        bottom = (g.V[g.F][:, :, 2] == 0.0).all(axis=1)
        top = (g.V[g.F][:, :, 2] == THICKNESS).all(axis=1)
        assert bottom.sum() == 2 and top.sum() == 2, g.name
        r = np.hypot(g.V[:, 0], g.V[:, 1])
        assert r.min() < r_disc < r.max(), f"{g.name} does not cut the rim"


def test_gears_gaps_are_apart():
    _, *gaps = primitives(build_case("gear:teeth=12").tree)
    angles = sorted(np.arctan2(g.V[:, 1].mean(), g.V[:, 0].mean()) % (2 * np.pi) for g in gaps)
    assert np.allclose(np.diff(angles), 2 * np.pi / 12)


@pytest.mark.parametrize("level,bars", [(1, 3), (2, 30), (3, 273)])
def test_menger_bars_run_from_face_to_face_of_the_cube(level, bars):
    cube, *prims = primitives(build_case(f"menger:level={level}").tree)
    side = float(3 ** level)
    assert len(prims) == bars
    for p in prims:
        lo, hi = p.V.min(axis=0), p.V.max(axis=0)
        along = [a for a in range(3) if lo[a] == 0.0 and hi[a] == side]
        assert len(along) == 1, p.name          # ends in two opposite face planes of the cube
        assert (p.V == np.round(p.V)).all()      # integer lattice: shared planes bit-identical
    assert cube.V.min() == 0.0 and cube.V.max() == side


@pytest.mark.parametrize("level", [1, 2])
def test_menger_bars_leave_the_menger_sponge(level):
    """Voxel count of the cube minus the bars: 20^level unit cells, the Menger sponge."""
    side = 3 ** level
    kept = np.ones((side,) * 3, dtype=bool)
    for lo, hi in bar_boxes(level):
        kept[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = False
    assert kept.sum() == 20 ** level


def test_sphere_union_neighbours_overlap():
    prims = primitives(build_case("sphere_union:n=27,subdiv=1").tree)
    centres = np.array([p.V.mean(axis=0) for p in prims])
    d = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    # every sphere overlaps its nearest neighbour, and a lattice has at least 3 per sphere
    assert (d.min(axis=1) < 2 * RADIUS).all()
    assert ((d < 2 * RADIUS).sum(axis=1) >= 3).all()
    assert d.min() > 0.5 * SPACING            # none coincides with another


def test_box_spheres_cut_the_box_and_each_other():
    box, *spheres = primitives(build_case("box_spheres:n=200").tree)
    assert len(spheres) == 200
    lo, hi = box.V.min(axis=0), box.V.max(axis=0)
    crossing = sum(bool(((p.V < lo) | (p.V > hi)).any() and ((p.V > lo) & (p.V < hi)).all(axis=1).any())
                   for p in spheres)
    assert crossing > 10, "spheres should cut the box's faces"
    centres = np.array([p.V.mean(axis=0) for p in spheres])
    radii = np.array([np.linalg.norm(p.V - c, axis=1).max() for p, c in zip(spheres, centres)])
    overlaps = sum(np.linalg.norm(centres[i] - centres[j]) < radii[i] + radii[j]
                   for i, j in itertools.combinations(range(len(spheres)), 2))
    assert overlaps > 50


@pytest.mark.skipif(not HAVE_CHEBURASHKA, reason=f"no cheburashka in {models_dir()}")
def test_scan_cuts_centres_spheres_on_the_models_surface():
    inst = build_case("scan_cuts:subdiv=0,cuts=4")
    model, *cuts = primitives(inst.tree)
    assert len(cuts) == 4
    for p in [model, *cuts]:
        assert_valid_primitive(p)
    for c in cuts:
        centre = c.V.mean(axis=0)
        assert min(np.linalg.norm(model.V - centre, axis=1)) < 1e-9, c.name
    assert build_case("scan_cuts:subdiv=0,cuts=4,seed=1").tree != inst.tree


def test_scan_cuts_is_skipped_without_its_model(tmp_path, monkeypatch):
    monkeypatch.setenv("CSGBENCH_MODELS", str(tmp_path))
    with pytest.raises(Skip):
        build_case("scan_cuts")


@pytest.mark.parametrize("spec", ["gear:teeth=2", "menger:level=4", "sphere_union:n=1",
                                  "box_spheres:n=0", "scan_cuts:cuts=0"])
def test_out_of_range_parameters_are_refused(spec):
    with pytest.raises(ValueError):
        build_case(spec)
