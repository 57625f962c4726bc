"""The kigumi baseline: the public implementation of Barki et al. 2015 ("Exact, robust, and
efficient regularized Booleans on general 3D meshes"), enhanced (its README).

The tree runs in one C++ call (``csgbench.baselines._kigumi.kigumi_evaluate``, built from
``baselines/cgal/kigumi/`` by ``make build`` when kigumi's headers are at ``KIGUMI_DIR``):
the postfix program of :mod:`csgbench.baselines._cgal_program`, one ``Boolean_region_builder`` per
pair of regions (kigumi's Boolean is binary; n-ary nodes are folded from the left), every
decision exact over CGAL's Epeck kernel, the result's vertices rounded once to doubles.
kigumi takes general meshes: open or closed, manifold or not, inside-out (an unbounded
region), the empty set and the universe; a complement is its operator F (A^c), so unbounded
trees are evaluated, not rewritten. Degenerate and self-overlapping faces, which its README
says must not occur, are found by its own ``Find_defects`` and refused with the count
(:class:`~csgbench.harness.evaluator.Unsupported`: outside its input domain, not a failure). The thread
count is kigumi's ``Threading_context`` (default: the CPUs the worker may use).
"""
from __future__ import annotations

import functools
import importlib
from pathlib import Path

from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result, Unavailable, \
    Unsupported
from csgbench.harness.tree import Node

from ._cgal_program import Program, flatten, run
from ._tree_ops import check_bound, remove_unreferenced, worker_cpus

__all__ = ["Kigumi"]

_WHO = "kigumi"
# What baselines/cgal/kigumi/prepare.sh leaves when it could not prepare the build.
_PREPARED = Path(__file__).resolve().parent.parent / "build" / "kigumi"
_CONVERT_PHASES = ("check_s", "convert_in_s", "convert_out_s")


def _load_module():
    try:
        return importlib.import_module("csgbench.baselines._kigumi")
    except Exception as exc:  # ImportError, or a broken extension module
        why = _PREPARED / "why"
        if why.is_file():
            raise Unavailable(f"{_WHO}: not built: {why.read_text().strip()} (set KIGUMI_DIR "
                              f"and run `make build`)") from exc
        raise Unavailable(f"{_WHO}: the module csgbench.baselines._kigumi is not built or does not load; "
                          f"run `make build` with kigumi's headers at KIGUMI_DIR "
                          f"({type(exc).__name__}: {exc})") from exc


class Kigumi(Evaluator):
    """kigumi's Boolean_region_builder (Epeck kernel), pairwise, complements native."""

    name = "kigumi"
    # From kigumi's README ("open or closed, manifold or non-manifold", "the empty set and the
    # universe") and checked by tests/test_baselines_peers.py; nary is False because each
    # builder mixes two regions (several operators at once, but of one pair).
    capabilities = Capabilities(nary=False, complement=True, unbounded_input=True,
                                nonmanifold_input=True, exact=True, threads=True)
    description = ("kigumi (Barki et al. 2015, enhanced): Boolean_region_builder on Epeck, "
                   "exact, pairwise; open / non-manifold / inside-out input, complements native")

    def version(self) -> str:
        try:
            return _load_module().kigumi_version()
        except Exception:
            return "unknown"

    def check_available(self) -> None:
        _load_module()

    def prepare(self, tree: Node, threads: int | None = None) -> tuple[Program, int]:
        """Flatten the tree (kigumi's conversion and checks run in compute, timed apart)."""
        check_bound(tree, _WHO)
        return flatten(tree), int(threads) if threads else worker_cpus()

    def compute(self, prepared: tuple[Program, int]) -> dict:
        """The one C++ call. Raises EvaluationError naming a refused primitive and its
        defect, or kigumi's own failure (e.g. "input meshes are inconsistently oriented")."""
        prog, threads = prepared
        module = _load_module()
        fn = functools.partial(module.kigumi_evaluate, threads=threads)
        try:
            return run(fn, prog, _WHO, _CONVERT_PHASES)
        except EvaluationError as exc:
            # Outside kigumi's documented input domain: refused, not failed (Barki's NO2).
            if isinstance(exc.__cause__, module.InputRefused):
                raise Unsupported(str(exc)) from exc
            raise

    def finish(self, computed: dict) -> Result:
        V, F = remove_unreferenced(computed["V"], computed["F"])
        counters = computed["counters"]
        return Result(V=V, F=F, unbounded=bool(computed["unbounded"]),
                      phases=computed["phases"], counters=counters,
                      threads=int(counters.get("threads", 0)) or None,
                      convert_s=computed["convert_s"],
                      notes="exact (Epeck); vertices rounded to nearest double once, at output")
