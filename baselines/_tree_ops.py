"""Helpers shared by the Python baselines: importing a library as an availability check,
complement elimination with the evaluator's name in the message, the pairwise fold, and mesh
clean-up. Which leaves are one primitive is :mod:`csgbench.harness.program`'s rule."""
from __future__ import annotations

import importlib
from importlib import metadata
import os
from types import ModuleType
from typing import Any, Callable

import numpy as np

from csgbench.harness.complements import eliminate_complements
from csgbench.harness.evaluator import Unavailable, Unsupported
from csgbench.harness.tree import Difference, Intersection, Node, Primitive, Union, iter_nodes

__all__ = ["require", "package_version", "bounded_tree",
           "remove_unreferenced", "check_bound", "fold_pairwise", "worker_cpus",
           "require_attributes"]


def require(module: str, who: str) -> ModuleType:
    """Import ``module`` or raise :class:`Unavailable` saying why ``who`` cannot run."""
    try:
        return importlib.import_module(module)
    except Exception as exc:  # ImportError, or a broken extension module
        raise Unavailable(f"{who}: cannot import {module}: {type(exc).__name__}: {exc}") from exc


def require_attributes(module: str, attrs: tuple[str, ...], who: str, dist: str) -> ModuleType:
    """Import ``module`` and check it has ``attrs`` (the API this evaluator calls), or raise
    :class:`Unavailable` naming the missing one and the installed version of ``dist``."""
    mod = require(module, who)
    for attr in attrs:
        if not hasattr(mod, attr):
            raise Unavailable(f"{who}: {dist} {package_version(dist)} has no {module}.{attr}")
    return mod


def package_version(dist: str) -> str:
    """The installed distribution's version, or ``"unknown"``."""
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "unknown"


def bounded_tree(tree: Node, who: str) -> Node:
    """``tree`` rewritten without complements (:func:`csgbench.harness.complements.eliminate_complements`).

    Raises
    ------
    Unsupported
        The tree denotes an unbounded set; the message names ``who`` and the node.
    """
    try:
        return eliminate_complements(tree)
    except Unsupported as exc:
        raise Unsupported(f"{who}: {exc}") from exc


def check_bound(tree: Node, who: str) -> None:
    """Raise ``ValueError`` if a leaf of ``tree`` has no mesh (a parsed, unbound tree)."""
    for n in iter_nodes(tree):
        if isinstance(n, Primitive) and (n.V is None or n.F is None):
            raise ValueError(f"{who}: primitive {n.name!r} has no mesh bound to it")


def remove_unreferenced(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop vertices no face uses, renumbering the faces."""
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    used, inv = np.unique(F.reshape(-1), return_inverse=True)
    return V[used], inv.reshape(-1, 3).astype(np.int64)


def fold_pairwise(tree: Node, leaf: Callable[[Primitive], Any],
                  combine: Callable[[str, Any, Any], Any]) -> tuple[Any, int]:
    """Evaluate a complement-free ``tree`` with a binary Boolean, folding each n-ary node from
    the left (``a + b + c`` -> ``(a + b) + c``; ``a - b - c`` -> ``(a - b) - c``).

    ``leaf(p)`` converts a primitive, ``combine(op, x, y)`` (``op`` one of ``"union"``,
    ``"intersection"``, ``"difference"``) is one binary step. Returns the result and the
    number of binary steps.
    """
    ops = {Union: "union", Intersection: "intersection", Difference: "difference"}
    steps = 0

    def ev(node: Node) -> Any:
        nonlocal steps
        if isinstance(node, Primitive):
            return leaf(node)
        op = ops.get(type(node))
        if op is None:
            raise TypeError(f"not a complement-free tree node: {type(node).__name__}")
        acc = ev(node.children[0])
        for c in node.children[1:]:
            acc = combine(op, acc, ev(c))
            steps += 1
        return acc

    return ev(tree), steps


def worker_cpus() -> int:
    """The CPUs this process may run on: what a TBB-based library sizes its pool by when it
    offers no thread setting (the harness pins the worker's CPUs)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1
