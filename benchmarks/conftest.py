"""Micro-benchmarks of ncsg (pytest-benchmark): `make microbench`.

Run: .venv/bin/pytest benchmarks --benchmark-only [--benchmark-autosave]. Per-unit costs are in
each benchmark's extra_info (ns per call, filter success rate, pairs per second, seconds per
triangle / face / sub-triangle)."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def build_case(spec: str):
    from csgbench import cases  # noqa: F401  (registers the cases)
    from csgbench.cases.registry import CASES, parse_spec
    name, params = parse_spec(spec)
    c = CASES[name]
    return c.build(**{k: c.params[k][1](v) for k, v in params.items()})


@pytest.fixture(scope="session")
def ring100():
    from csgbench.evaluator.adapter import flatten
    inst = build_case("ring_spheres:n=100")
    return inst, flatten(inst.tree)
