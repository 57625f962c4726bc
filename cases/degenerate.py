"""Barki et al. 2015, §8.2: degenerate and special inputs, as functions and as cases.

Functions (reusable on any closed mesh):

* :func:`open_combinatorially` -- T-junctions: geometrically closed, combinatorially open;
* :func:`inject_zero_area` -- collinear zero-area triangles that leave the solid unchanged;
* :func:`rotated_copy` -- a mesh rotated slightly about its bounding-box centre;
* :func:`nested_shells` -- a hollow sphere (outer sphere and inverted inner sphere) in one mesh;
* :func:`disjoint_components` -- several separate closed components as one mesh.

A vertex inserted on an edge is the edge's midpoint, and only edges whose midpoint is exactly
representable in float64 are used, so the inserted vertex lies exactly on the edge: the
T-junctions close the surface exactly and the inserted triangles have exactly zero area.
"""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Difference, Intersection, Primitive, Union

from . import shapes
from .converters import choice, flag, in_range
from .models import SHAPES, operand_mesh
from .pair import place_pair
from .registry import built, case

__all__ = ["open_combinatorially", "inject_zero_area", "rotated_copy", "nested_shells",
           "disjoint_components", "exact_midpoint_edges"]

OPS = {"union": Union, "intersection": Intersection, "difference": Difference}


# ---------------------------------------------------------------- functions
def exact_midpoint_edges(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directed edges ``u -> v`` (one per undirected edge used by exactly two faces, taken in
    the face that uses it first) whose midpoint is exactly representable.

    Returns
    -------
    E : #E by 2 int64, the directed edges
    face : #E int64, the face that has ``u -> v``
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    nf = len(F)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    fid = np.tile(np.arange(nf), 3)
    key = np.sort(e, axis=1)
    _, first, inv, count = np.unique(key, axis=0, return_index=True, return_inverse=True,
                                     return_counts=True)
    inv = inv.reshape(-1)
    two = count == 2
    E, face = e[first[two]], fid[first[two]]
    a, b = V[E[:, 0]], V[E[:, 1]]
    s = a + b
    bb = s - a
    err = (a - (s - bb)) + (b - bb)                    # rounding error of a + b (TwoSum)
    with np.errstate(over="ignore", invalid="ignore"):
        ok = (err == 0).all(1) & np.isfinite(s).all(1) & ((0.5 * s) * 2.0 == s).all(1)
    return E[ok], face[ok]


def _pick(E, face, want: int, rng: np.random.Generator):
    """Up to ``want`` of the edges, in random order, no two in the same face."""
    used = set()
    out = []
    for i in rng.permutation(len(E)):
        if len(out) == want:
            break
        if face[i] in used:
            continue
        used.add(int(face[i]))
        out.append(i)
    return np.array(out, dtype=np.int64)


def _split(V, F, E, face, picked, sliver: bool):
    V = np.asarray(V, dtype=np.float64).copy()
    F = np.asarray(F, dtype=np.int64).copy()
    new_v, new_f = [], []
    for n, i in enumerate(picked):
        u, v = E[i]
        f = F[face[i]]
        w = f[(list(f).index(u) + 2) % 3]                # the third vertex of u -> v -> w
        m = len(V) + n
        new_v.append(0.5 * (V[u] + V[v]))
        F[face[i]] = (u, m, w)
        new_f.append((m, v, w))
        if sliver:
            new_f.append((m, u, v))                      # zero area: m is on u-v
    if not new_v:
        return V, F
    return (np.ascontiguousarray(np.vstack([V, new_v])),
            np.ascontiguousarray(np.vstack([F, np.array(new_f, dtype=np.int64)])))


def open_combinatorially(V: np.ndarray, F: np.ndarray, fraction: float,
                         rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Insert a vertex at the midpoint of about ``fraction`` of the edges, splitting only the
    face on one side of each edge: T-junctions. The surface stays geometrically closed (the
    point lies exactly on the edge) but becomes combinatorially open: each T-junction leaves
    three boundary edges (``u-v`` on one side, ``u-m`` and ``m-v`` on the other).

    Parameters
    ----------
    V : #V by 3 float64
    F : #F by 3 int64, closed
    fraction : float in [0, 1]
        Of the mesh's edges; fewer are opened when fewer have an exact midpoint (count the
        new vertices to know).
    rng : numpy Generator

    Returns
    -------
    V2 : #V2 by 3 float64, ``V`` then the inserted vertices
    F2 : #F2 by 3 int64, one more face per inserted vertex
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValueError("fraction must be in [0, 1]")
    n_edges = len(F) * 3 // 2
    E, face = exact_midpoint_edges(V, F)
    picked = _pick(E, face, int(round(fraction * n_edges)), rng)
    return _split(V, F, E, face, picked, sliver=False)


def inject_zero_area(V: np.ndarray, F: np.ndarray, count: int,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Insert ``count`` zero-area triangles: for an edge ``u -> v`` of face ``(u, v, w)``, put
    ``m`` at its midpoint, split the face into ``(u, m, w)``, ``(m, v, w)`` and add the
    collinear triangle ``(m, u, v)``, which pairs with the other face's ``v -> u``. The mesh
    stays closed, oriented and edge-manifold and bounds the same solid.

    Returns
    -------
    V2 : #V2 by 3 float64, ``V`` then the inserted vertices
    F2 : #F2 by 3 int64, two more faces per inserted vertex (one of them zero-area)
    """
    if count < 0:
        raise ValueError("count must be >= 0")
    E, face = exact_midpoint_edges(V, F)
    picked = _pick(E, face, int(count), rng)
    return _split(V, F, E, face, picked, sliver=True)


def rotated_copy(V: np.ndarray, F: np.ndarray, angle: float,
                 axis=(0.267, 0.535, 0.802)) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` rotated by ``angle`` degrees about ``axis`` through its bounding-box
    centre."""
    V = np.asarray(V, dtype=np.float64)
    c = 0.5 * (V.min(axis=0) + V.max(axis=0))
    R = shapes.rotation_about(axis, np.radians(angle))
    return shapes.transform(V - c, R, c), np.asarray(F, dtype=np.int64).copy()


def nested_shells(outer: float = 1.0, inner: float = 0.6, slices: int = 24, stacks: int = 12,
                  rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A hollow ball as one mesh: the outer sphere outward, the inner sphere inverted
    (facing the cavity); the inner one randomly rotated when ``rng`` is given.

    Returns
    -------
    V : #V by 3 float64
    F : #F by 3 int64 (``4 * slices * (stacks - 1)``), positive volume
    """
    if not 0 < inner < outer:
        raise ValueError("nested_shells needs 0 < inner < outer")
    Vo, Fo = shapes.uv_sphere((0.0, 0.0, 0.0), outer, slices, stacks)
    Vi, Fi = shapes.uv_sphere((0.0, 0.0, 0.0), inner, slices, stacks)
    if rng is not None:
        Vi = shapes.transform(Vi, shapes.random_rotation(rng))
    return shapes.concatenate([(Vo, Fo), (Vi, shapes.flip(Fi))])


def disjoint_components(meshes) -> tuple[np.ndarray, np.ndarray]:
    """Several closed meshes ``[(V, F), ...]`` (that must not touch) as one mesh."""
    return shapes.concatenate(meshes)


# ---------------------------------------------------------------- cases
_MODEL_HELP = f"model name (file or stem) or shape: {', '.join(SHAPES)}"


def _model_pair(model: str, seed: int):
    """The model and a rotated, offset copy of it (as :class:`pair.Pair`), with warnings."""
    V, F, warnings = operand_mesh(model)
    rng = np.random.default_rng(seed)
    Va, Vb = place_pair(V, V, rng, 0.1, 1.0)
    return (Va, F), (Vb, F.copy()), warnings, rng


def _degrade(who: str, V, F, want: int, warnings: list[str], fn):
    """``fn(V, F)``, with a warning when fewer vertices than ``want`` could be inserted."""
    V2, F2 = fn(V, F)
    got = len(V2) - len(V)
    if got < want:
        warnings.append(f"{who}: only {got} of the {want} vertices asked for were inserted "
                        f"(edges need an exact midpoint, and one per face)")
    return V2, F2


_MODEL_PARAM = ("spot", str, _MODEL_HELP)
_RES_PARAM = (12, in_range(int, 3), "sphere resolution (>= 3): 2*res slices by res stacks")


def _degraded_pair_case(name: str, description: str, amount: str, amount_param: tuple,
                        defects: str, count_of, degrade) -> None:
    """Register the case ``name``: P op Q of :func:`_model_pair`, each operand degraded by
    ``degrade(V, F, amount, rng)`` (``count_of(F, amount)`` ``defects`` wanted, ``F`` the
    first operand's faces); ``reference=1`` gives the operands without them."""
    @case(name, description,
          {"model": _MODEL_PARAM,
           amount: amount_param,
           "op": ("union", choice(*OPS), "union, intersection or difference"),
           "seed": (0, int, "seed of the placement and of the edges chosen"),
           "reference": (0, flag, f"1: the operands without {defects}")})
    def build(model: str, op: str, seed: int, reference: int, **given):
        (Va, Fa), (Vb, Fb), warnings, rng = _model_pair(model, seed)
        if not reference:
            x = given[amount]
            want = count_of(Fa, x)
            Va, Fa = _degrade("P", Va, Fa, want, warnings, lambda V, F: degrade(V, F, x, rng))
            Vb, Fb = _degrade("Q", Vb, Fb, want, warnings, lambda V, F: degrade(V, F, x, rng))
        return built(OPS[op](Primitive("P", Va, Fa), Primitive("Q", Vb, Fb)), warnings)


_degraded_pair_case(
    "opened",
    "Barki 2015 §8.2 combinatorial opening: P op Q, P the model and Q a rotated, offset copy "
    "of it, both with T-junctions (vertices inserted exactly on a fraction of the edges, on "
    "one side only): geometrically closed, combinatorially open. reference=1 gives the same "
    "operands unopened, whose result must be the same set.",
    "fraction", (0.05, float, "fraction of the edges given a T-junction"), "T-junctions",
    lambda F, fraction: int(round(fraction * (len(F) * 3 // 2))), open_combinatorially)

_degraded_pair_case(
    "zero_area",
    "Barki 2015 §8.2 degenerate facets: P op Q, P the model and Q a rotated, offset copy of "
    "it, each with `count` zero-area (collinear) triangles inserted along edges; still "
    "closed, oriented, bounding the same solids. reference=1 gives the operands without "
    "them.",
    "count", (50, int, "zero-area triangles per operand"), "zero-area triangles",
    lambda F, count: count, inject_zero_area)


@case("rotated_copy",
      "Barki 2015 §8.2: a model and a copy of it slightly rotated about its bounding-box "
      "centre (difference: many small disconnected pieces).",
      {"model": _MODEL_PARAM,
       "angle": (1.0, float, "rotation of the copy, degrees"),
       "op": ("difference", choice(*OPS), "difference (P - P_rot), union or intersection")})
def rotated_copy_case(model: str, angle: float, op: str):
    if angle == 0:
        raise ValueError("rotated_copy: angle must not be 0 (that is the equivalent case)")
    V, F, warnings = operand_mesh(model)
    Vr, Fr = rotated_copy(V, F, angle)
    return built(OPS[op](Primitive("P", V, F), Primitive("P_rot", Vr, Fr)), warnings)


@case("hollow_sphere",
      "Barki 2015 intra-mesh disjointness (nested): one primitive 'shell' made of a unit "
      "sphere and an inverted sphere of radius 0.6 inside it, combined with a sphere 'cutter' "
      "(radius 0.7) that crosses both surfaces.",
      {"op": ("difference", choice("none", *OPS), "shell op cutter; none: the shell alone"),
       "res": _RES_PARAM,
       "seed": (0, int, "seed of the rotations")})
def hollow_sphere(op: str, res: int, seed: int):
    rng = np.random.default_rng(seed)
    shell = Primitive("shell", *nested_shells(1.0, 0.6, 2 * res, res, rng))
    if op == "none":
        return shell
    V, F = shapes.uv_sphere((0.0, 0.0, 0.0), 0.7, 2 * res, res)
    cutter = Primitive("cutter", shapes.transform(V, shapes.random_rotation(rng),
                                                  (0.9, 0.1, 0.05)), F)
    return OPS[op](shell, cutter)


@case("disjoint",
      "Barki 2015 intra-mesh disjointness: one primitive 'parts' of n separate spheres (radius "
      "0.4, 1 apart along x) combined with a box 'bar' running through all of them.",
      {"n": (4, in_range(int, 1, 1000), "number of components, 1..1000"),
       "op": ("union", choice(*OPS), "parts op bar"),
       "res": _RES_PARAM,
       "seed": (0, int, "seed of the spheres' rotations")})
def disjoint(n: int, op: str, res: int, seed: int):
    rng = np.random.default_rng(seed)
    V, F = shapes.uv_sphere((0.0, 0.0, 0.0), 0.4, 2 * res, res)
    parts = disjoint_components(
        [(shapes.transform(V, shapes.random_rotation(rng), (float(i), 0.0, 0.0)), F)
         for i in range(n)])
    bar = shapes.box((-0.6, -0.13, -0.11), (n - 0.4, 0.17, 0.15))
    return OPS[op](Primitive("parts", *parts), Primitive("bar", *bar))
