"""Scene level: ncsg vs manifold3d on Ring - 100 spheres (compute only, as the harness times it)."""
import pytest


@pytest.mark.parametrize("evaluator", ["ncsg", "manifold3d"])
def test_ring100(benchmark, ring100, evaluator):
    from csgbench.harness.registry import get_evaluator
    inst, _ = ring100
    ev = get_evaluator(evaluator)
    prepared = ev.prepare(inst.tree, None)
    benchmark.pedantic(ev.compute, args=(prepared,), rounds=3, iterations=1, warmup_rounds=1)
