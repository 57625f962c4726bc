"""Operand families: seeded generators of the operands ``P``, ``Q``, ``R`` of the identities.

Each family is one kind of input of Barki et al. 2015 §8.2 ("Ascertaining benchmark"), named
and selectable (``--family``), so a sweep can focus on one. Where a family tests one of the
topologies of Barki's Table 5 its :attr:`Family.topology` names that row, and the topology
table is derived from the verdicts of that family:

=====================  ===========================  ==========================================
family                 Table 5 row                  operands
=====================  ===========================  ==========================================
primitives             --                           spheres, boxes, cylinders, tori at several
                                                    resolutions, random rigid motion and scale
models                 --                           real models (``csgbench.cases.models.models_dir``),
                                                    normalized, random rotation and offset
unbounded              unboundedness                primitives, randomly flipped as complement
                                                    nodes (at least one flipped)
inside_out             -- (extra row)               the same flips as inside-out meshes (only
                                                    for evaluators with ``unbounded_input``)
rotated_copy           --                           a model (or shape) with two slightly
                                                    rotated copies of itself
equivalent             equivalence                  ``Q`` ``P``'s triangles in another order
complementary          complementarity              ``Q`` the complement of such a ``Q``
inter_mesh_disjoint    inter_mesh_disjointness      operands whose boundaries do not meet:
                                                    disjoint or nested
intra_mesh_disjoint    intra_mesh_disjointness      operands made of disjoint components or
                                                    nested shells (a hollow ball)
non_manifold           non_manifoldness             grids of cubes meeting along edges or at
                                                    corners, shifted copies (coincident faces)
coplanar               --                           axis-aligned boxes meeting in exactly
                                                    coplanar faces (shared, flush, touching)
rotated_coplanar       --                           the same boxes all turned by one random
                                                    rotation: nearly, not exactly, coplanar
combinatorially_open   combinatorial_opening        vertices inserted on edges (T-junctions):
                                                    geometrically closed, combinatorially open
degenerate_facets      degenerate_facets            injected zero-area triangles
cumulative             --                           the result of an earlier Boolean, computed
                                                    by an exact baseline in a worker
mixed                  --                           each operand of a random kind, random flips
self_intersecting      -- (extra row)               closed meshes overlapping themselves
                                                    (squeezed tori, tubes along self-crossing
                                                    or doubled curves), 2-3 overlapping
                                                    components in one mesh, cow and horse
                                                    (evaluators with self_intersecting_input)
=====================  ===========================  ==========================================

An operand set is generated once per ``(family, seed)`` and saved (:meth:`OperandSet.save`);
every law and every evaluator then uses the saved meshes. The generator's random state is
seeded from the seed and the family's name, so ``--family F --seed S`` draws the same operands
whatever else the sweep selects.

A plug-in like the other cases: what needs the harness's engine (a worker evaluating the
cumulative family's first Booleans, ncsg's exact self-intersection test) comes in through
:class:`GenContext`, from the identity sweep (:mod:`csgbench.harness.identities.sweep`).

The degenerate-configuration helpers come from :mod:`csgbench.cases.degenerate` and
:mod:`csgbench.cases.cube_grid` (T-junctions, zero-area facets, rotated copies, nested shells,
disjoint components, cube grids).
"""
from __future__ import annotations

import functools
import json
import os
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from csgbench.harness.atomic import atomic_write
from csgbench.harness.names import select_names
from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.tree import Complement, Node, Primitive

__all__ = ["Operand", "OperandSet", "Family", "FAMILIES", "family_names", "select_families",
           "GenContext", "OperandSkip", "generate", "TOPOLOGY_ROWS", "NAMES"]

NAMES = ("P", "Q", "R")

#: The rows of Barki 2015 Table 5, in its order.
TOPOLOGY_ROWS = ("non_manifoldness", "unboundedness", "intra_mesh_disjointness",
                 "inter_mesh_disjointness", "equivalence", "complementarity",
                 "combinatorial_opening", "degenerate_facets")


class OperandSkip(Exception):
    """This operand set cannot be made here (a missing model, a failed cumulative step)."""


# ---------------------------------------------------------------- data
@dataclass
class Operand:
    """One operand: a mesh, how it was made, and whether it is flipped.

    flip : ``None``; ``"node"`` -- the operand is the complement of the mesh (a
        :class:`~csgbench.harness.tree.Complement` node in the trees); ``"mesh"`` -- the mesh is stored
        inside-out (faces reversed) and denotes the unbounded set by itself.
    """
    name: str
    V: np.ndarray
    F: np.ndarray
    kind: str
    params: dict = field(default_factory=dict)
    transform: dict | None = None
    flip: str | None = None
    notes: list[str] = field(default_factory=list)

    def node(self) -> Node:
        p = Primitive(self.name, self.V, self.F)
        return Complement(p) if self.flip == "node" else p

    def describe(self) -> dict:
        rep = inspect_mesh(self.V, self.F)
        return {"name": self.name, "kind": self.kind, "params": self.params,
                "transform": self.transform, "flip": self.flip, "notes": list(self.notes),
                "vertices": rep.n_vertices, "faces": rep.n_faces, "closed": rep.closed,
                "oriented": rep.oriented, "manifold": rep.manifold,
                "nonmanifold_edges": rep.nonmanifold_edges,
                "nonmanifold_vertices": nonmanifold_vertex_count(self.F),
                "boundary_edges": rep.boundary_edges, "volume": rep.volume}


@dataclass
class OperandSet:
    family: str
    seed: int
    operands: dict[str, Operand] = field(default_factory=dict)
    skipped: str | None = None          # the reason, when the set could not be made
    notes: list[str] = field(default_factory=list)

    def nodes(self) -> dict[str, Node]:
        return {n: op.node() for n, op in self.operands.items()}

    def describe(self) -> list[dict]:
        """Per operand: how it was made and its mesh checks (kept in the saved file)."""
        cached = getattr(self, "_described", None)
        if cached is None:
            cached = [self.operands[n].describe() for n in NAMES if n in self.operands]
            self._described = cached
        return [dict(d) for d in cached]

    # -- files
    def save(self, path: str | os.PathLike) -> None:
        """One ``.npz``: ``V_P``, ``F_P``, ... and a JSON ``meta`` (written atomically)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {}
        meta = {"family": self.family, "seed": self.seed, "skipped": self.skipped,
                "notes": self.notes, "operands": [], "describe": self.describe()}
        for n, op in self.operands.items():
            arrays[f"V_{n}"], arrays[f"F_{n}"] = op.V, op.F
            d = asdict(op)
            del d["V"], d["F"]
            meta["operands"].append(d)
        atomic_write(path, lambda tmp: np.savez(tmp, meta=np.array(json.dumps(_plain(meta))), **arrays))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "OperandSet":
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            ops = {}
            for d in meta["operands"]:
                n = d["name"]
                ops[n] = Operand(V=z[f"V_{n}"], F=z[f"F_{n}"], **d)
        out = cls(meta["family"], int(meta["seed"]), ops, meta.get("skipped"),
                  meta.get("notes") or [])
        if meta.get("describe") is not None:
            out._described = meta["describe"]
        return out


def nonmanifold_vertex_count(F: np.ndarray) -> int:
    """Vertices whose incident faces form more than one group connected through edges at the
    vertex: non-manifold vertices where solids touch at a corner only (the ends of a
    non-manifold edge are not counted: the faces there are joined through that edge)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0:
        return 0
    n = 3 * len(F)
    corner_v = F.reshape(-1)                                  # corner i = 3 f + k
    nxt = np.roll(F, -1, axis=1).reshape(-1)
    prv = np.roll(F, 1, axis=1).reshape(-1)
    corners = np.arange(n)
    # two corners at one vertex are joined when their faces share an edge through it
    keys = np.concatenate([np.stack([corner_v, nxt], 1), np.stack([corner_v, prv], 1)])
    who = np.concatenate([corners, corners])
    _, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(inv, kind="stable")
    same = inv[order][1:] == inv[order][:-1]
    a, b = who[order][:-1][same], who[order][1:][same]
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, label = connected_components(g, directed=False)
    fans = np.unique(np.stack([corner_v, label], 1), axis=0)[:, 0]
    return int(np.count_nonzero(np.bincount(fans) > 1))


def _plain(v):
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    return v


@dataclass
class GenContext:
    """What a generator may need besides its random state.

    models_dir : folder of the real models (``None``: :func:`csgbench.cases.models.models_dir`).
    max_model_faces : models larger than this are not drawn at full resolution, nor
        decimated to more faces than this (time on 2 cores).
    cumulative_evaluator : the exact baseline computing the cumulative family's first Booleans.
    scratch : a folder for the cumulative family's worker files.
    self_intersection_test : the exact test a model must pass (:mod:`csgbench.cases.decimate`; None:
        closed and oriented suffices).
    evaluate : ``evaluate(tree, evaluator)`` -> ``(V, F, unbounded)``, the tree evaluated by an
        evaluator (in a worker of its own: the identity sweep's); raises ``RuntimeError``
        saying why it could not be. The cumulative family's first Booleans.
    """
    models_dir: str | None = None
    max_model_faces: int = 20000
    cumulative_evaluator: str = "libigl-nary"
    timeout_s: float | None = 300.0
    mem_limit_mb: float | None = None
    scratch: str | None = None
    self_intersection_test: Callable | None = None
    evaluate: Callable | None = None


@dataclass(frozen=True)
class Family:
    name: str
    description: str
    topology: str | None
    generate: Callable[[np.random.Generator, GenContext], list[Operand]]
    needs_capability: str | None = None   # an evaluator without it gets "unsupported"


FAMILIES: dict[str, Family] = {}


def _family(name: str, description: str, topology: str | None = None,
            needs_capability: str | None = None):
    def deco(fn):
        FAMILIES[name] = Family(name, description, topology, fn, needs_capability)
        return fn
    return deco


def family_names() -> list[str]:
    return list(FAMILIES)


def select_families(spec: str | list[str] | None) -> list[str]:
    """Family names from ``"all"``, ``"a,b"`` or a list of such strings (registry order)."""
    return select_names(spec, FAMILIES, "family")


def family_rng(family: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(family.encode())])


def generate(family: str, seed: int, ctx: GenContext | None = None) -> OperandSet:
    """The operand set of ``family`` for ``seed`` (never raises for a skip: see ``skipped``)."""
    fam = FAMILIES[family]
    ctx = ctx or GenContext()
    rng = family_rng(family, seed)
    try:
        ops = fam.generate(rng, ctx)
    except OperandSkip as exc:
        return OperandSet(family, seed, {}, skipped=str(exc))
    except Exception as exc:  # cases.Skip (a missing model) and the like
        from . import Skip
        if isinstance(exc, Skip):
            return OperandSet(family, seed, {}, skipped=str(exc))
        raise
    return OperandSet(family, seed, {op.name: op for op in ops})


# ---------------------------------------------------------------- shapes and placement
SHAPE_KINDS = ("sphere", "icosphere", "box", "cylinder", "torus")
CONVEX_KINDS = ("sphere", "icosphere", "box", "cylinder")


def _shape(rng: np.random.Generator, kinds=SHAPE_KINDS) -> tuple[np.ndarray, np.ndarray, str, dict]:
    """A small closed shape about 2 units across, centred at the origin."""
    from . import shapes
    kind = str(rng.choice(list(kinds)))
    if kind == "sphere":
        p = {"slices": int(rng.choice([8, 12, 16, 20])), "stacks": int(rng.choice([6, 8, 10]))}
        V, F = shapes.uv_sphere((0.0, 0.0, 0.0), 1.0, p["slices"], p["stacks"])
    elif kind == "icosphere":
        p = {"subdivisions": int(rng.choice([1, 2]))}
        V, F = shapes.icosphere((0.0, 0.0, 0.0), 1.0, p["subdivisions"])
    elif kind == "box":
        half = rng.uniform(0.5, 1.0, 3)
        p = {"half": half.round(6).tolist(), "n": int(rng.choice([1, 2, 3]))}
        V, F = shapes.box_subdivided(-np.array(p["half"]), np.array(p["half"]), p["n"])
    elif kind == "cylinder":
        p = {"radius": round(float(rng.uniform(0.5, 0.9)), 6),
             "half_height": round(float(rng.uniform(0.6, 1.0)), 6),
             "segments": int(rng.choice([8, 12, 16, 24])), "rings": int(rng.choice([1, 2]))}
        V, F = shapes.cylinder((0.0, 0.0, -p["half_height"]), (0.0, 0.0, p["half_height"]),
                               p["radius"], p["segments"], p["rings"])
    else:
        p = {"R": 0.75, "r": round(float(rng.uniform(0.2, 0.35)), 6),
             "major": int(rng.choice([12, 16, 24])), "minor": int(rng.choice([6, 8, 10]))}
        V, F = shapes.torus((0.0, 0.0, 0.0), p["R"], p["r"], p["major"], p["minor"])
    return V, F, kind, p


def _rigid(rng: np.random.Generator, V: np.ndarray, spread: float = 0.35,
           scale_range=(0.7, 1.3), rotate: bool = True) -> tuple[np.ndarray, dict]:
    """``V`` scaled, rotated (uniform random rotation) and moved by a Gaussian offset."""
    from . import shapes
    R = shapes.random_rotation(rng) if rotate else np.eye(3)
    s = float(rng.uniform(*scale_range)) if scale_range else 1.0
    t = rng.standard_normal(3) * spread
    return shapes.transform(V, R, t, s), {"R": R.tolist(), "t": t.tolist(), "scale": s}


def _placed(rng, name: str, kinds=SHAPE_KINDS, spread: float = 0.35) -> Operand:
    V, F, kind, p = _shape(rng, kinds)
    W, tf = _rigid(rng, V, spread)
    return Operand(name, W, F, kind, p, tf)


def _radius(V: np.ndarray) -> float:
    """The farthest vertex from the origin (shapes are made centred at the origin)."""
    return float(np.linalg.norm(V, axis=1).max())


def _inradius(V: np.ndarray, F: np.ndarray) -> float:
    """Distance from the origin to the nearest face plane (origin inside a convex mesh)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return float(np.einsum("ij,ij->i", n, a).min())


def _snap(V: np.ndarray, step: float = 2.0 ** -24) -> np.ndarray:
    """Coordinates rounded to multiples of ``step`` (a power of two), so that every edge
    midpoint is exactly representable (for exact T-junctions)."""
    return np.ascontiguousarray(np.round(np.asarray(V) / step) * step)


# ---------------------------------------------------------------- models
#: the lower resolutions every model is also drawn at (decimated, checked; csgbench.cases.decimate)
DECIMATED_FACES = (1000, 3000)


def _model_summary(f: Path, scratch: str | None) -> tuple[int, bool] | None:
    """``(faces, closed and oriented)`` of a model file, or None if unreadable; kept in
    ``<scratch>/models/`` by name, size and mtime, because every batch worker of a sweep is a
    new process and reading the large models (the horse, the bunny) takes seconds."""
    from .models import read_mesh_file
    st = f.stat()
    cache = (Path(scratch) / "models" / f"{f.name}.{st.st_size}.{int(st.st_mtime_ns)}.json"
             if scratch else None)
    if cache is not None and cache.exists():
        try:
            d = json.loads(cache.read_text())
            return None if d.get("unreadable") else (int(d["faces"]), bool(d["ok"]))
        except (ValueError, KeyError, OSError):
            pass
    try:
        V, F = read_mesh_file(f)
        rep = inspect_mesh(V, F)
        out = (int(len(F)), bool(rep.closed and rep.oriented))
        d = {"faces": out[0], "ok": out[1]}
    except ValueError:
        out, d = None, {"unreadable": True}
    if cache is not None:
        atomic_write(cache, lambda tmp: tmp.write_text(json.dumps(d)))
    return out


@functools.lru_cache(maxsize=8)
def _model_pool_cached(folder: str, max_faces: int, stamp: tuple,
                       scratch: str | None = None) -> tuple[tuple[str, str, int | None], ...]:
    from .models import MESH_EXTENSIONS
    out = []
    for f in sorted(Path(folder).iterdir()):
        if f.suffix.lower() not in MESH_EXTENSIONS:
            continue
        summary = _model_summary(f, scratch)
        if summary is None:
            continue
        faces, ok = summary
        if faces <= max_faces and ok:
            out.append((f.name, str(f), None))
        out.extend((f.name, str(f), n) for n in DECIMATED_FACES
                   if n < faces and n <= max_faces)
    return tuple(out)


def model_pool(ctx: GenContext) -> list[tuple[str, str, int | None]]:
    """``(file name, path, faces)`` of the models that may be drawn: each closed, oriented
    model of at most ``max_model_faces`` at full resolution (``faces`` None), and every model
    decimated to each of :data:`DECIMATED_FACES` up to ``max_model_faces`` (used only if the
    decimated mesh is valid, see :func:`_model_mesh`)."""
    from .models import models_dir
    folder = Path(ctx.models_dir) if ctx.models_dir else models_dir()
    if not folder.is_dir():
        return []
    stamp = tuple((f.name, f.stat().st_mtime) for f in sorted(folder.iterdir()))
    return list(_model_pool_cached(str(folder), int(ctx.max_model_faces), stamp, ctx.scratch))


def _model_mesh(entry: tuple[str, str, int | None],
                ctx: GenContext | None = None) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """A pool entry's mesh, normalized; :class:`csgbench.cases.decimate.DecimationError` if the
    decimated mesh is not valid."""
    from . import shapes
    from .models import normalize, read_mesh_file
    name, path, faces = entry
    notes = []
    if faces is None:
        V, F = read_mesh_file(path)
        _check_full_resolution(path, os.stat(path).st_mtime,
                               ctx.self_intersection_test if ctx else None)
    else:
        from .decimate import decimated_model
        cache = Path(ctx.scratch) / "decimated" if ctx is not None and ctx.scratch else None
        V, F = decimated_model(path, faces, cache, ctx.self_intersection_test if ctx else None)
        notes.append(f"{name} decimated to {len(F)} faces")
    if inspect_mesh(V, F).volume < 0:
        F = shapes.flip(F)
        notes.append(f"{name} is inside-out; flipped to face outward")
    return normalize(V, 2.0), F, notes


@functools.lru_cache(maxsize=32)
def _check_full_resolution(path: str, mtime: float, self_intersection_test=None) -> None:
    """A full-resolution model must be a valid operand too (cow.obj intersects itself)."""
    from .decimate import check_operand
    from .models import read_mesh_file
    check_operand(*read_mesh_file(path), self_intersection_test)


def _draw_model(rng, ctx: GenContext, pool) -> tuple[tuple, np.ndarray, np.ndarray, list[str]]:
    """A random pool entry with a valid mesh: the drawn one, else the next valid one."""
    from .decimate import DecimationError
    start = int(rng.integers(len(pool)))
    for k in range(len(pool)):
        entry = pool[(start + k) % len(pool)]
        try:
            V, F, notes = _model_mesh(entry, ctx)
        except DecimationError:
            continue
        return entry, V, F, notes
    raise OperandSkip("no model of the pool gives a valid operand")


def _model_operand(rng, name: str, ctx: GenContext, pool=None) -> Operand:
    pool = model_pool(ctx) if pool is None else pool
    if not pool:
        from .models import models_dir
        raise OperandSkip(f"no closed model in {ctx.models_dir or models_dir()} "
                          f"(set CSGBENCH_MODELS)")
    (fname, _, faces), V, F, notes = _draw_model(rng, ctx, pool)
    W, tf = _rigid(rng, V, spread=0.25, scale_range=None)
    return Operand(name, W, F, f"model:{fname}",
                   {"model": fname, "size": 2.0, "faces": int(len(F)),
                    "decimated_to": faces}, tf, None, notes)


# ---------------------------------------------------------------- other operand kinds
def _grid(rng, name: str, general: bool | None = None) -> Operand:
    from .cube_grid import occupancy, voxel_boundary
    pattern = str(rng.choice(["checker", "edge", "vertex"]))
    nx, ny = int(rng.choice([2, 3])), int(rng.choice([2, 3]))
    nz = int(rng.choice([2, 3])) if pattern == "vertex" else int(rng.choice([1, 2]))
    V, F = voxel_boundary(occupancy(nx, ny, nz, pattern))
    V = V - np.floor(0.5 * np.array([nx, ny, nz]))   # integer shift: exact
    p = {"pattern": pattern, "nx": nx, "ny": ny, "nz": nz}
    return Operand(name, np.ascontiguousarray(V), F, "cube_grid", p, None)


def _components(rng, name: str) -> Operand:
    from . import shapes
    from .degenerate import disjoint_components
    n = int(rng.integers(2, 5))
    parts, kinds = [], []
    for i in range(n):
        V, F, kind, _ = _shape(rng)
        V = V * (0.4 / _radius(V))
        V = shapes.transform(V, shapes.random_rotation(rng), (0.9 * i - 0.45 * (n - 1), 0, 0))
        parts.append((V, F))
        kinds.append(kind)
    V, F = disjoint_components(parts)
    W, tf = _rigid(rng, V, spread=0.2, scale_range=(0.9, 1.2))
    return Operand(name, W, F, "components", {"n": n, "kinds": kinds}, tf)


def _shell(rng, name: str) -> Operand:
    from .degenerate import nested_shells
    res = int(rng.choice([6, 8, 10]))
    inner = round(float(rng.uniform(0.45, 0.7)), 6)
    V, F = nested_shells(1.0, inner, 2 * res, res, rng)
    W, tf = _rigid(rng, V, spread=0.3, scale_range=(0.8, 1.2))
    return Operand(name, W, F, "hollow_sphere", {"inner": inner, "res": res}, tf)


def _opened(rng, name: str) -> Operand:
    from .degenerate import open_combinatorially
    op = _placed(rng, name)
    V = _snap(op.V)
    frac = round(float(rng.uniform(0.05, 0.3)), 4)
    V2, F2 = open_combinatorially(V, op.F, frac, rng)
    op.V, op.F = V2, F2
    op.params = dict(op.params, shape=op.kind, opened_fraction=frac,
                     inserted_vertices=int(len(V2) - len(V)), snapped=2.0 ** -24)
    op.kind = "opened"
    return op


def _zero_area(rng, name: str) -> Operand:
    from .degenerate import inject_zero_area
    op = _placed(rng, name)
    V = _snap(op.V)
    count = int(rng.integers(4, 21))
    V2, F2 = inject_zero_area(V, op.F, count, rng)
    op.V, op.F = V2, F2
    op.params = dict(op.params, shape=op.kind, zero_area_faces=int(len(V2) - len(V)),
                     snapped=2.0 ** -24)
    op.kind = "zero_area"
    return op


def _flip_some(rng, ops: list[Operand], mode: str, p: float = 0.5) -> list[Operand]:
    flips = rng.random(len(ops)) < p
    if not flips.any():
        flips[int(rng.integers(len(ops)))] = True
    for op, f in zip(ops, flips):
        if f:
            _flip(op, mode)
    return ops


def _flip(op: Operand, mode: str) -> None:
    from . import shapes
    op.flip = mode
    if mode == "mesh":
        op.F = shapes.flip(op.F)


# ---------------------------------------------------------------- the families
@_family("primitives", "spheres, icospheres, boxes, cylinders, tori at several resolutions, "
         "each randomly scaled, rotated and moved so they overlap")
def _gen_primitives(rng, ctx):
    return [_placed(rng, n) for n in NAMES]


@_family("models", "real models (closed, at most --max-model-faces faces) normalized to a "
         "diagonal of 2, randomly rotated and offset; R a primitive")
def _gen_models(rng, ctx):
    pool = model_pool(ctx)
    return [_model_operand(rng, "P", ctx, pool), _model_operand(rng, "Q", ctx, pool),
            _placed(rng, "R")]


@_family("unbounded", "primitives, each flipped with probability 1/2 (at least one) as a "
         "complement node: unbounded operands", topology="unboundedness")
def _gen_unbounded(rng, ctx):
    return _flip_some(rng, [_placed(rng, n) for n in NAMES], "node")


@_family("inside_out", "primitives, each flipped with probability 1/2 (at least one) as an "
         "inside-out mesh denoting the unbounded set (evaluators with unbounded_input only)",
         needs_capability="unbounded_input")
def _gen_inside_out(rng, ctx):
    return _flip_some(rng, [_placed(rng, n) for n in NAMES], "mesh")


@_family("rotated_copy", "a model (or a generated stand-in shape when no model is there) and "
         "two copies of it rotated by 0.2-3 degrees about random axes through its centre")
def _gen_rotated(rng, ctx):
    from .degenerate import rotated_copy
    from .models import SHAPES, normalize
    models = model_pool(ctx)
    shapes_ = [n for n in SHAPES if n != "box"]
    k = int(rng.integers(len(shapes_) + len(models)))
    notes = []
    if k < len(shapes_):
        V, F = SHAPES[shapes_[k]]()
        V, kind = normalize(V, 2.0), f"shape:{shapes_[k]}"
    else:
        (fname, _, _), V, F, notes = _draw_model(rng, ctx, models)
        kind = f"model:{fname}"
    out = [Operand("P", V, F, kind, {}, None, None, notes)]
    for n in ("Q", "R"):
        angle = round(float(rng.uniform(0.2, 3.0)), 6)
        axis = rng.standard_normal(3)
        axis = (axis / np.linalg.norm(axis)).round(6)
        Vr, Fr = rotated_copy(V, F, angle, tuple(axis))
        out.append(Operand(n, Vr, Fr, kind, {"rotated_copy_of": "P", "angle_deg": angle,
                                             "axis": axis.tolist()}, None, None, list(notes)))
    return out


def _equivalent_operand(rng, P: Operand, R: Operand, flip: str | None) -> list[Operand]:
    """P, Q = P's triangles in another order (a distinct mesh with P's surface, so that an
    evaluator is given two primitives and must find them equivalent), R. The reordering's
    seed is drawn after R, so P and R are what they were when Q was a plain copy."""
    seed = int(rng.integers(2**31))
    from .shapes import reordered
    V, F = reordered(P.V, P.F, seed)
    Q = Operand("Q", V, F, P.kind, dict(P.params, copy_of="P", reordered_seed=seed),
                P.transform, flip=flip)
    return [P, Q, R]


@_family("equivalent", "Q P's triangles in another order (equivalent operands); R a primitive",
         topology="equivalence")
def _gen_equivalent(rng, ctx):
    P = _placed(rng, "P")
    return _equivalent_operand(rng, P, _placed(rng, "R"), None)


@_family("complementary", "Q the complement of P's triangles in another order "
         "(complementary operands); R a primitive", topology="complementarity")
def _gen_complementary(rng, ctx):
    P = _placed(rng, "P")
    return _equivalent_operand(rng, P, _placed(rng, "R"), "node")


@_family("inter_mesh_disjoint", "operands whose boundaries do not meet: all apart, nested "
         "(R inside Q inside P) or one inside and one apart", topology="inter_mesh_disjointness")
def _gen_inter_disjoint(rng, ctx):
    from . import shapes
    layout = str(rng.choice(["apart", "nested", "inside_and_apart"]))
    ops = []
    if layout == "apart":
        d = rng.standard_normal(3)
        d /= np.linalg.norm(d)
        x = 0.0
        for n in NAMES:
            V, F, kind, p = _shape(rng)
            V = shapes.transform(V, shapes.random_rotation(rng), None, float(rng.uniform(0.6, 1.0)))
            r = _radius(V)
            x += r
            ops.append(Operand(n, V + x * d, F, kind, p, {"offset": (x * d).tolist()}))
            x += r + float(rng.uniform(0.05, 0.5))
        return ops
    # nested: Q inside the convex P (near P's centre), and R inside Q or away from P
    V, F, kind, p = _shape(rng, CONVEX_KINDS)
    V = shapes.transform(V, shapes.random_rotation(rng))
    ops.append(Operand("P", V, F, kind, p, {"layout": layout}))
    room = _inradius(V, F)                      # P is convex and centred at the origin
    Vq, Fq, kq, pq = _shape(rng, CONVEX_KINDS)
    Vq = shapes.transform(Vq, shapes.random_rotation(rng))
    off = rng.standard_normal(3)
    off *= 0.1 * room / np.linalg.norm(off)
    sq = 0.75 * (room - np.linalg.norm(off)) / _radius(Vq)
    ops.append(Operand("Q", Vq * sq + off, Fq, kq, pq,
                       {"scale": sq, "t": off.tolist(), "inside": "P", "layout": layout}))
    if layout == "nested":
        room_q = _inradius(Vq * sq, Fq)         # about Q's own centre
        Vr, Fr, kr, pr = _shape(rng, CONVEX_KINDS)
        Vr = shapes.transform(Vr, shapes.random_rotation(rng))
        sr = 0.7 * room_q / _radius(Vr)
        ops.append(Operand("R", Vr * sr + off, Fr, kr, pr,
                           {"scale": sr, "t": off.tolist(), "inside": "Q", "layout": layout}))
        return ops
    # inside_and_apart: R away from P
    Vr, Fr, kr, pr = _shape(rng, SHAPE_KINDS)
    Vr = shapes.transform(Vr, shapes.random_rotation(rng), None, float(rng.uniform(0.5, 1.0)))
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    gap = _radius(ops[0].V) + _radius(Vr) + float(rng.uniform(0.05, 0.5))
    ops.append(Operand("R", Vr + gap * d, Fr, kr, pr, {"offset": (gap * d).tolist()}))
    return ops


@_family("intra_mesh_disjoint", "P several disjoint components in one mesh, Q a hollow ball "
         "(outer sphere and inverted inner sphere in one mesh), R a primitive or more "
         "components", topology="intra_mesh_disjointness")
def _gen_intra_disjoint(rng, ctx):
    P = _components(rng, "P")
    Q = _shell(rng, "Q")
    R = _components(rng, "R") if rng.random() < 0.5 else _placed(rng, "R")
    return [P, Q, R]


@_family("non_manifold", "grids of unit cubes meeting only along edges or at corners "
         "(non-manifold edges and vertices); Q and R copies shifted by whole or half cells "
         "(coincident faces) or moved rigidly at random", topology="non_manifoldness")
def _gen_non_manifold(rng, ctx):
    P = _grid(rng, "P")
    out = [P]
    for n in ("Q", "R"):
        g = _grid(rng, n) if rng.random() < 0.5 else Operand(n, P.V.copy(), P.F.copy(),
                                                             P.kind, dict(P.params, copy_of="P"))
        if rng.random() < 0.5:
            axis = np.zeros(3)
            axis[int(rng.integers(3))] = 1.0
            shift = float(rng.choice([0.5, 1.0, 2.0]))
            g.V = g.V + shift * axis
            g.transform = {"t": (shift * axis).tolist(), "aligned": True}
        else:
            g.V, g.transform = _rigid(rng, g.V, spread=0.4, scale_range=(0.6, 1.0))
        out.append(g)
    return out


_COPLANAR_LAYOUTS = ("shared_face", "partial_face", "inside_flush", "overlap_flush",
                     "edge_contact")


def _dyadic_box(rng, name: str, lo, hi, layout: str) -> Operand:
    """An axis-aligned box on the 1/8 grid, each side an n by n grid (n = 1, 2 or 3), so
    coincident faces of two boxes are exactly coplanar but usually triangulated differently."""
    from . import shapes
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = int(rng.integers(1, 4))
    V, F = shapes.box_subdivided(lo, hi, n)
    return Operand(name, np.ascontiguousarray(V), F, "box",
                   {"lo": lo.tolist(), "hi": hi.tolist(), "n": n, "layout": layout}, None)


@_family("coplanar", "axis-aligned boxes on a 1/8 grid meeting in exactly coplanar faces: "
         "Q shares a whole face of P from outside, part of a face, lies inside P flush with "
         "1-3 of its faces, overlaps P flush with a face plane, or touches it along an edge; "
         "R flush with a face plane of P or Q, or a random primitive; differently "
         "triangulated faces; each operand flipped (complement node) with probability 0.2")
def _gen_coplanar(rng, ctx):
    g = lambda a, b: float(rng.integers(int(a * 8), int(b * 8) + 1)) / 8.0  # noqa: E731
    lo = np.array([g(-1.0, -0.5) for _ in range(3)])
    hi = np.array([g(0.25, 1.0) for _ in range(3)])
    P = _dyadic_box(rng, "P", lo, hi, "base")
    layout = str(rng.choice(list(_COPLANAR_LAYOUTS)))
    ax = int(rng.integers(3))
    qlo, qhi = lo.copy(), hi.copy()
    if layout == "shared_face":         # the same face from the other side: opposite faces
        qlo[ax], qhi[ax] = hi[ax], hi[ax] + g(0.25, 0.75)
    elif layout == "partial_face":      # touching from outside, shifted in the face plane
        qlo[ax], qhi[ax] = hi[ax], hi[ax] + g(0.25, 0.75)
        for k in range(3):
            if k != ax:
                d = g(0.125, 0.5) * (1 if rng.random() < 0.5 else -1)
                qlo[k], qhi[k] = lo[k] + d, hi[k] + d
    elif layout == "inside_flush":      # inside P, flush with 1-3 faces: same-side faces
        for k in range(3):
            qlo[k] = lo[k] if rng.random() < 0.5 else lo[k] + g(0.125, 0.25)
            qhi[k] = hi[k] if rng.random() < 0.5 else hi[k] - g(0.125, 0.25)
        if np.allclose(qlo, lo) and np.allclose(qhi, hi):
            qhi[ax] = hi[ax] - 0.125
    elif layout == "overlap_flush":     # overlapping P, one face plane in common
        qlo[ax], qhi[ax] = lo[ax] + g(0.125, 0.25), hi[ax] + g(0.25, 0.5)
        k = (ax + 1) % 3
        qlo[k], qhi[k] = lo[k] + g(0.125, 0.25), hi[k]
    else:                               # edge contact: diagonal neighbour along one axis
        k = (ax + 1) % 3
        qlo[ax], qhi[ax] = hi[ax], hi[ax] + g(0.25, 0.5)
        qlo[k], qhi[k] = hi[k], hi[k] + g(0.25, 0.5)
    Q = _dyadic_box(rng, "Q", qlo, qhi, layout)
    if rng.random() < 0.6:              # R flush with a face plane of P or Q
        base_lo, base_hi = (lo, hi) if rng.random() < 0.5 else (qlo, qhi)
        rlo = np.minimum(base_lo, base_hi) + np.array([g(-0.25, 0.25) for _ in range(3)])
        rhi = rlo + np.array([g(0.25, 0.75) for _ in range(3)])
        k = int(rng.integers(3))
        if rng.random() < 0.5:
            rlo[k] = base_lo[k]
            rhi[k] = max(rhi[k], rlo[k] + 0.25)
        else:
            rhi[k] = base_hi[k]
            rlo[k] = min(rlo[k], rhi[k] - 0.25)
        R = _dyadic_box(rng, "R", rlo, rhi, "flush")
    else:
        R = _placed(rng, "R")
    ops = [P, Q, R]
    for op in ops:
        if rng.random() < 0.2:
            _flip(op, "node")
    return ops


@_family("rotated_coplanar", "the coplanar family's operands all turned by one random "
         "rotation, their corners rounded to doubles after it (a CAD part rotated after it was "
         "modelled): faces that shared a plane are nearly, not exactly, coplanar and cross "
         "each other inside their overlap")
def _gen_rotated_coplanar(rng, ctx):
    from .shapes import random_rotation
    ops = _gen_coplanar(rng, ctx)
    R = random_rotation(rng)
    for op in ops:
        op.V = op.V @ R.T
        op.transform = dict(op.transform or {}, rotation=R.tolist())
    return ops


@_family("combinatorially_open", "primitives (coordinates snapped to 2^-24) with vertices "
         "inserted exactly at the midpoints of 5-30% of the edges on one side only "
         "(T-junctions)", topology="combinatorial_opening")
def _gen_opened(rng, ctx):
    return [_opened(rng, n) for n in NAMES]


@_family("degenerate_facets", "primitives (coordinates snapped to 2^-24) with 4-20 injected "
         "zero-area (collinear) triangles each", topology="degenerate_facets")
def _gen_zero_area(rng, ctx):
    return [_zero_area(rng, n) for n in NAMES]


@_family("cumulative", "P (and Q with probability 1/2) the result of a Boolean of two "
         "primitives computed by an exact baseline (--cumulative-baseline) in a worker")
def _gen_cumulative(rng, ctx):
    out = [_cumulative(rng, "P", ctx)]
    out.append(_cumulative(rng, "Q", ctx) if rng.random() < 0.5 else _placed(rng, "Q"))
    out.append(_placed(rng, "R"))
    return out


def _cumulative(rng, name: str, ctx: GenContext) -> Operand:
    from csgbench.harness.tree import Difference, Intersection, Union, format_tree
    ops = {"union": Union, "intersection": Intersection, "difference": Difference}
    op = str(rng.choice(list(ops)))
    A, B = _placed(rng, "A", spread=0.25), _placed(rng, "B", spread=0.25)
    tree = ops[op](Primitive("A", A.V, A.F), Primitive("B", B.V, B.F))
    if ctx.evaluate is None:
        raise OperandSkip(f"cumulative operand {name}: no evaluator to compute it with")
    try:
        V, F, unbounded = ctx.evaluate(tree, ctx.cumulative_evaluator)
    except RuntimeError as exc:
        raise OperandSkip(f"cumulative operand {name}: {ctx.cumulative_evaluator} could not "
                          f"compute {format_tree(tree)}: {exc}") from None
    if len(F) == 0 or unbounded:
        raise OperandSkip(f"cumulative operand {name}: {op} of the two primitives is "
                          f"{'unbounded' if unbounded else 'empty'}")
    return Operand(name, V, F, "cumulative",
                   {"op": op, "evaluator": ctx.cumulative_evaluator,
                    "A": {"kind": A.kind, "params": A.params, "transform": A.transform},
                    "B": {"kind": B.kind, "params": B.params, "transform": B.transform}})


_MIXED_KINDS = ("primitive", "model", "grid", "components", "shell", "opened", "zero_area")


@_family("mixed", "each operand of a random kind (primitive, model, cube grid, components, "
         "hollow ball, T-junctions, zero-area facets), flipped (complement node) with "
         "probability 0.3")
def _gen_mixed(rng, ctx):
    pool = model_pool(ctx)
    out = []
    for n in NAMES:
        kinds = [k for k in _MIXED_KINDS if k != "model" or pool]
        k = str(rng.choice(kinds))
        if k == "primitive":
            op = _placed(rng, n)
        elif k == "model":
            op = _model_operand(rng, n, ctx, pool)
        elif k == "grid":
            op = _grid(rng, n)
            op.V, op.transform = _rigid(rng, op.V * 0.6, spread=0.3, scale_range=None)
        elif k == "components":
            op = _components(rng, n)
        elif k == "shell":
            op = _shell(rng, n)
        elif k == "opened":
            op = _opened(rng, n)
        else:
            op = _zero_area(rng, n)
        if rng.random() < 0.3:
            _flip(op, "node")
        out.append(op)
    return out


# ---------------------------------------------------------------- self-intersecting operands
#: the real models known to intersect themselves (cases/pair.py), drawn by that family
SELF_INTERSECTING_MODELS = ("cow.obj", "horse.ply")
_SELF_KINDS = ("squeezed_torus", "figure_eight", "double_loop", "overlapping", "model")


def _self_model_operand(rng, name: str, ctx: GenContext) -> Operand:
    """cow or horse, at full resolution (if at most ``max_model_faces``) or decimated to one
    of :data:`DECIMATED_FACES`, checked closed and oriented only (self-intersections are the
    point); its own self-intersections are kept whatever the resolution."""
    from . import shapes
    from .decimate import DecimationError, decimated_model
    from .models import normalize, read_mesh_file
    pool = [e for e in model_pool(ctx) if e[0] in SELF_INTERSECTING_MODELS]
    if not pool:
        raise OperandSkip(f"none of {', '.join(SELF_INTERSECTING_MODELS)} in the models folder")
    start = int(rng.integers(len(pool)))
    cache = Path(ctx.scratch) / "decimated" if ctx.scratch else None
    for k in range(len(pool)):
        fname, path, faces = pool[(start + k) % len(pool)]
        notes = []
        try:
            if faces is None:
                V, F = read_mesh_file(path)
            else:
                V, F = decimated_model(path, faces, cache)  # self-intersections kept
                notes.append(f"{fname} decimated to {len(F)} faces")
        except DecimationError:
            continue
        if inspect_mesh(V, F).volume < 0:
            F = shapes.flip(F)
            notes.append(f"{fname} is inside-out; flipped to face outward")
        W, tf = _rigid(rng, normalize(V, 2.0), spread=0.25, scale_range=None)
        return Operand(name, W, F, f"model:{fname}",
                       {"model": fname, "size": 2.0, "faces": int(len(F)),
                        "decimated_to": faces}, tf, None, notes)
    raise OperandSkip("no self-intersecting model gives a closed, oriented operand")


def _self_intersecting(rng, name: str, ctx: GenContext, kinds=_SELF_KINDS) -> Operand:
    from . import self_intersecting as si
    kind = str(rng.choice(list(kinds)))
    if kind == "model":
        return _self_model_operand(rng, name, ctx)
    if kind == "squeezed_torus":
        p = {"b": round(float(rng.uniform(0.15, 0.3)), 6), "r": round(float(rng.uniform(0.35, 0.5)), 6),
             "major": int(rng.choice([16, 24, 32])), "minor": int(rng.choice([6, 8]))}
        V, F = si.squeezed_torus(1.0, p["b"], p["r"], p["major"], p["minor"])
    elif kind in ("figure_eight", "double_loop"):
        p = {"radius": round(float(rng.uniform(0.12, 0.25)), 6),
             "samples": int(rng.choice([24, 32, 48])), "sides": int(rng.choice([6, 8]))}
        curve = (si.figure_eight(p["samples"]) if kind == "figure_eight"
                 else si.double_loop(p["samples"]))
        V, F = si.tube(curve, p["radius"], p["sides"])
    else:  # two or three closed shapes overlapping, in one mesh
        n = int(rng.integers(2, 4))
        parts, kinds_ = [], []
        for i in range(n):
            Vi, Fi, ki, _ = _shape(rng)
            Vi = _turned_and_moved(rng, Vi * (0.6 / _radius(Vi)), 0.3)
            parts.append((Vi, Fi))
            kinds_.append(ki)
        V, F = si.overlapping_components(parts)
        p = {"n": n, "kinds": kinds_}
    W, tf = _rigid(rng, V, spread=0.3, scale_range=(0.8, 1.2))
    return Operand(name, W, F, kind, p, tf)


def _turned_and_moved(rng, V: np.ndarray, spread: float) -> np.ndarray:
    """``V`` randomly rotated and moved by a Gaussian offset of ``spread``."""
    from . import shapes
    return shapes.transform(V, shapes.random_rotation(rng), rng.standard_normal(3) * spread)


@_family("self_intersecting", "closed meshes that intersect themselves: squeezed tori, tubes "
         "along a self-crossing or doubled curve (winding number 2), two or three overlapping "
         "closed shapes in one mesh, cow and horse (full or decimated); R a primitive with "
         "probability 1/3 (evaluators with self_intersecting_input only)",
         needs_capability="self_intersecting_input")
def _gen_self_intersecting(rng, ctx):
    P = _self_intersecting(rng, "P", ctx)
    Q = _self_intersecting(rng, "Q", ctx)
    R = _placed(rng, "R") if rng.random() < 1 / 3 else _self_intersecting(rng, "R", ctx)
    return [P, Q, R]
