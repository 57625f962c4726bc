"""Seeded random CSG trees, the cases of ``csgbench random-trees`` (:mod:`csgbench.harness.random_trees`).

Each seed gives one tree of 2 to 10 primitives (spheres, boxes, cylinders, tori at a few
resolutions, and clean real models when the models folder has them) under random rigid
transforms and scales, joined by random operators (n-ary union and intersection,
difference, complement); with ``self_intersecting`` > 0 some leaves are closed meshes that
intersect themselves (:mod:`csgbench.cases.self_intersecting`).
"""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union

from . import self_intersecting as si
from . import shapes
from .models import load_model, normalize
from .skip import Skip

__all__ = ["random_tree"]

_SHAPES = ("sphere", "box", "cylinder", "torus")
_MODELS = ("spot.obj", "homer.obj", "cheburashka.obj", "fandisk.obj")
_SELF_SHAPES = ("squeezed_torus", "figure_eight", "double_loop", "overlapping")


def _self_intersecting_mesh(rng: np.random.Generator) -> tuple[str, np.ndarray, np.ndarray]:
    kind = _SELF_SHAPES[rng.integers(len(_SELF_SHAPES))]
    res = int(rng.choice([8, 12, 16]))
    if kind == "squeezed_torus":
        V, F = si.squeezed_torus(0.8, rng.uniform(0.1, 0.2), rng.uniform(0.25, 0.35), 2 * res, 6)
    elif kind == "figure_eight":
        V, F = si.tube(si.figure_eight(3 * res, 0.8), rng.uniform(0.12, 0.2), 6)
    elif kind == "double_loop":
        V, F = si.tube(si.double_loop(4 * res, 0.6, 0.1), rng.uniform(0.1, 0.16), 6)
    else:
        parts = []
        for _ in range(int(rng.integers(2, 4))):
            Vi, Fi = shapes.uv_sphere((0, 0, 0), rng.uniform(0.35, 0.55), res, max(res // 2, 4))
            parts.append(((Vi @ shapes.random_rotation(rng).T) + rng.uniform(-0.3, 0.3, 3), Fi))
        V, F = si.overlapping_components(parts)
    return kind, V, F


def _leaf(rng: np.random.Generator, name: str, use_models: bool, self_intersecting: float = 0.0):
    if self_intersecting > 0 and rng.random() < self_intersecting:
        kind, V, F = _self_intersecting_mesh(rng)
        R = shapes.random_rotation(rng)
        return Primitive(f"{kind}{name}", (V @ R.T) * rng.uniform(0.8, 1.2) + rng.uniform(-0.5, 0.5, 3), F)
    kinds = _SHAPES + (("model",) if use_models else ())
    kind = kinds[rng.integers(len(kinds))]
    res = int(rng.choice([8, 12, 16]))
    if kind == "sphere":
        V, F = shapes.uv_sphere((0, 0, 0), 0.8, res, max(res // 2, 4))
    elif kind == "box":
        V, F = shapes.box((-0.6, -0.5, -0.4), (0.6, 0.5, 0.4))
    elif kind == "cylinder":
        V, F = shapes.cylinder((0, 0, -0.8), (0, 0, 0.8), 0.45, res, 2)
    elif kind == "torus":
        V, F = shapes.torus((0, 0, 0), 0.6, 0.25, res, max(res // 2, 4))
    else:
        try:
            V, F = load_model(_MODELS[rng.integers(len(_MODELS))])
        except Skip:
            V, F = shapes.uv_sphere((0, 0, 0), 0.8, res, res // 2)
        else:
            V = normalize(V, 1.8)
    R = shapes.random_rotation(rng)
    t = rng.uniform(-0.5, 0.5, 3)
    s = rng.uniform(0.7, 1.2)
    return Primitive(f"{kind}{name}", (V @ R.T) * s + t, F)


def random_tree(seed: int, min_leaves: int = 2, max_leaves: int = 10, use_models: bool = True,
                self_intersecting: float = 0.0):
    """The tree of one seed (deterministic); ``self_intersecting``: the probability of a
    self-intersecting leaf (0: the trees of earlier versions, seed for seed)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(min_leaves, max_leaves + 1))
    nodes = [_leaf(rng, str(i), use_models, self_intersecting) for i in range(n)]
    while len(nodes) > 1:
        k = int(min(len(nodes), rng.integers(2, 4)))
        idx = sorted(rng.choice(len(nodes), size=k, replace=False), reverse=True)
        kids = [nodes.pop(i) for i in idx]
        op = (Union, Intersection, Difference)[rng.integers(3)]
        node = op(*kids)
        if rng.random() < 0.15:
            node = Complement(node)
        nodes.append(node)
    return nodes[0]
