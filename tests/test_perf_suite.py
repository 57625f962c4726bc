"""The perf suite of issue #16 and its one-thread ncsg variant."""
from __future__ import annotations

import importlib.util

import pytest

from csgbench.cases import CASES, parse_spec
from csgbench.harness.registry import get_evaluator
from csgbench.harness.selection import select_evaluators
from csgbench.harness.suites import (PERF_EVALUATORS, PERF_RING_CASES, QUICKCSG_CASES, SPROCKET,
                            SUITES)

HAVE_NCSG = importlib.util.find_spec("csgbench.evaluator._ncsg") is not None
PERF = SUITES["perf"]


def test_the_perf_suite_holds_every_scene_kind_of_issue_16():
    cases = set(PERF.cases)
    assert set(PERF_RING_CASES) == {f"ring_spheres:n={n}" for n in range(100, 801, 100)}
    assert set(PERF_RING_CASES) <= cases
    assert set(QUICKCSG_CASES[:6]) <= cases and SPROCKET in cases
    assert {"bigcylinder:n=28", "cube_sphere_sphere", "pair:a=cheburashka,b=fandisk,op=union",
            "sphere_union:n=216", "box_spheres:n=200"} <= cases
    names = {parse_spec(c)[0] for c in cases}
    assert {"gear", "menger", "scan_cuts", "scad", "csg", "equivalent"} <= names
    assert names <= set(CASES), names - set(CASES)


def test_the_perf_suite_times_ncsg_on_all_and_one_thread_against_manifold3d():
    assert PERF.repeat >= 5
    assert PERF.evaluators == PERF_EVALUATORS
    assert {"ncsg", "ncsg-1t", "manifold3d"} <= set(PERF.evaluators)
    assert PERF.reference is False and SUITES["default"].reference is True


def test_ncsg_1t_is_selectable_by_name_but_not_part_of_all():
    assert select_evaluators("ncsg-1t,manifold3d") == ["ncsg-1t", "manifold3d"]
    assert "ncsg-1t" not in select_evaluators("all")
    assert get_evaluator("ncsg-1t").name == "ncsg-1t"


@pytest.mark.skipif(not HAVE_NCSG, reason="ncsg module not built")
@pytest.mark.parametrize("requested", [None, 2, 4])
def test_ncsg_1t_runs_on_one_thread_whatever_is_requested(requested):
    from csgbench.cases import build_case
    tree = build_case("ring_spheres:n=4").tree
    assert get_evaluator("ncsg-1t").evaluate(tree, requested).threads == 1
    if requested:
        assert get_evaluator("ncsg").evaluate(tree, requested).threads == requested
