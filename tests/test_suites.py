"""The benchmark suites: what `make bench` runs is well formed."""
from __future__ import annotations

import pytest

from harness.registry import EVALUATORS
from harness.suites import SUITES


@pytest.mark.parametrize("name", sorted(SUITES))
def test_a_suites_default_evaluators_are_registered(name):
    named = SUITES[name].evaluators
    assert named is None or (named and set(named) <= set(EVALUATORS)), named


def test_the_default_suite_leaves_openscad_to_the_real_scene_suites():
    # openscad's render takes minutes on the ring scenes; the default bench must stay short
    assert "openscad" not in SUITES["default"].evaluators
    assert SUITES["quickcsg"].evaluators is None and SUITES["thingicsg"].evaluators is None
