"""Kernels: exact predicates, broad phase + trimming, triangle-triangle tests, per-phase costs."""
import numpy as np
import pytest

bench = pytest.importorskip("csgbench.evaluator._ncsg_bench")


def _quads(kind: str, n: int = 200_000) -> np.ndarray:
    rng = np.random.default_rng(1)
    Q = rng.uniform(-1, 1, (n, 4, 3))
    if kind == "near_coplanar":   # d on the plane of a, b, c up to one rounding: the filter fails often
        u, v = rng.uniform(0, 1, (2, n, 1))
        Q[:, 3] = Q[:, 0] + u * (Q[:, 1] - Q[:, 0]) + v * (Q[:, 2] - Q[:, 0])
    return np.ascontiguousarray(Q)


@pytest.mark.parametrize("kind", ["random", "near_coplanar"])
def test_orient3d(benchmark, kind):
    Q = _quads(kind)
    r = benchmark.pedantic(bench.orient3d_batch, args=(Q, 5), rounds=3, iterations=1)
    benchmark.extra_info.update(ns_per_call=r["ns_per_call"], filter_success=r["filter_success"])
    assert 0 <= r["filter_success"] <= 1


@pytest.mark.parametrize("trim", [True, False])
def test_broad_phase_and_tritri_ring100(benchmark, ring100, trim):
    _, fl = ring100
    r = benchmark.pedantic(bench.scene_kernels, args=(fl.V, fl.F, fl.ops, trim), rounds=3, iterations=1)
    benchmark.extra_info.update({k: r[k] for k in (
        "pairs", "dead_triangles", "intersecting_pairs", "ns_per_triangle_broad_phase",
        "tritri_per_s", "trim_s")})
    assert r["pairs"] > 0


def test_phase_costs_ring100(benchmark, ring100):
    """The whole evaluation; per-unit costs of each phase from its phases and counters."""
    from csgbench.evaluator import _ncsg
    _, fl = ring100
    r = benchmark.pedantic(_ncsg.evaluate, args=(fl.V, fl.F, fl.names, fl.ops),
                           kwargs=dict(threads=1), rounds=3, iterations=1)
    ph, c = dict(r["phases"]), dict(r["counters"])
    benchmark.extra_info.update(
        broad_phase_ns_per_triangle=1e9 * ph["octree"] / c["input_triangles"],
        trim_ns_per_triangle=1e9 * ph["trim"] / c["input_triangles"],
        intersection_ns_per_pair=1e9 * ph["intersection"] / max(1, c["candidate_pairs"]),
        tessellate_us_per_face=1e6 * ph["tessellate"] / max(1, c["intersected_faces"]),
        tessellate_us_per_subtri=1e6 * ph["tessellate"] / max(1, c["sub_triangles"]),
        flood_ns_per_atom=1e9 * ph["classification"] / max(1, c["input_triangles"] + c["sub_triangles"]),
        **{f"phase_{k}": v for k, v in ph.items()}, **c)
