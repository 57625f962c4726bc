"""The benchmark suites: what `make bench` runs is well formed."""
from __future__ import annotations

import pytest

from csgbench.harness.registry import EVALUATORS, VARIANTS
from csgbench.harness.suites import SMALL_SCAD, SPROCKET, SUITES, Suite


@pytest.mark.parametrize("name", sorted(SUITES))
def test_a_suites_default_evaluators_are_registered(name):
    named = SUITES[name].evaluators
    assert named is None or (named and set(named) <= set(EVALUATORS) | set(VARIANTS)), named


def test_the_default_suite_runs_openscad_only_on_the_small_program():
    # openscad's render takes minutes on the ring scenes; the default bench must stay short
    plan = SUITES["default"].plan()
    on = {e: set(cases) for cases, evs in plan for e in evs}
    assert on["openscad"] == {SMALL_SCAD}
    assert SUITES["quickcsg"].evaluators is None and SUITES["thingicsg"].evaluators is None


def test_the_default_suite_runs_every_evaluator_once_and_the_fast_ones_everywhere():
    suite = SUITES["default"]
    plan = suite.plan()
    evaluators = [e for _, evs in plan for e in evs]
    assert sorted(evaluators) == sorted(EVALUATORS)          # every one, in one group only
    on = {e: set(cases) for cases, evs in plan for e in evs}
    for fast in ("ncsg", "manifold3d", "meshlib"):
        assert on[fast] == set(suite.cases)
    heavy = {"ring_spheres:n=100", "bigcylinder:n=28", SPROCKET}
    for slow in ("libigl", "libigl-nary", "cgal-nef", "cgal-corefine", "kigumi", "openscad"):
        assert on[slow] and not on[slow] & heavy, slow
    # Barki's Table 1 pair keeps its exact evaluators, kigumi (Barki's own) among them
    assert "pair:a=cheburashka,b=fandisk,op=union" in on["kigumi"] & on["cgal-corefine"]


def test_the_default_suite_covers_what_the_readme_promises():
    names = {c.partition(":")[0] for c in SUITES["default"].cases}
    assert {"ring_spheres", "bigcylinder", "cube_sphere_sphere", "pair", "equivalent"} <= names
    assert SPROCKET in SUITES["default"].cases and SMALL_SCAD in SUITES["default"].cases


def test_evaluators_named_on_the_command_line_run_every_case():
    suite = SUITES["default"]
    assert suite.plan(["cgal-nef"]) == [(list(suite.cases), ["cgal-nef"])]
    assert SUITES["quickcsg"].plan() == [(list(SUITES["quickcsg"].cases), ["all"])]


def test_a_restricted_group_must_name_cases_of_the_suite():
    bad = Suite(cases=("a",), repeat=1, timeout_s=1.0, mem_limit_mb=1.0, description="",
                evaluators=("ncsg", "libigl"), restricted=((("libigl",), ("b",)),))
    with pytest.raises(ValueError, match="not in the suite"):
        bad.plan()
