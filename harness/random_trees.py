"""Seeded random CSG trees checked against an exact oracle: ``csgbench random-trees``.

Each seed gives one tree of 2 to 10 primitives (spheres, boxes, cylinders, tori at a few
resolutions, and clean real models when the models folder has them) under random rigid
transforms and scales, joined by random operators (n-ary union and intersection,
difference, complement). ``--self-intersecting P`` makes each leaf, with probability P, a
closed mesh that intersects itself (a squeezed torus, a tube along a self-crossing or doubled
curve, two or three overlapping shapes in one mesh: ``cases.self_intersecting``), whose solid
is where its winding number is positive; use an oracle that takes them (``libigl-nary``).
The evaluator under test and the oracle (default ``cgal-nef``)
evaluate it; the verdict is ``agree`` when both succeed with the same unbounded flag, both
outputs closed and oriented, and relative volume difference and Hausdorff distance (to the
bounding-box diagonal) within ``tol``. A disagreement saves the tree and both results under
``<out dir>/failures/random-<seed>-<evaluator>/`` with the command that reproduces it.

Trees are checked in batches inside one worker process (worker start-up would otherwise
dominate); a batch whose worker dies is checked again tree by tree, so a crash is pinned on
its tree and recorded as ``error``.
"""
from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

import numpy as np

__all__ = ["random_tree", "check_trees", "run_random_trees", "add_parser"]

_SHAPES = ("sphere", "box", "cylinder", "torus")
_MODELS = ("spot.obj", "homer.obj", "cheburashka.obj", "fandisk.obj")


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


_SELF_SHAPES = ("squeezed_torus", "figure_eight", "double_loop", "overlapping")


def _self_intersecting_mesh(rng: np.random.Generator) -> tuple[str, np.ndarray, np.ndarray]:
    from cases import self_intersecting as si
    from cases import shapes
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
            parts.append(((Vi @ _random_rotation(rng).T) + rng.uniform(-0.3, 0.3, 3), Fi))
        V, F = si.overlapping_components(parts)
    return kind, V, F


def _leaf(rng: np.random.Generator, name: str, use_models: bool, self_intersecting: float = 0.0):
    from cases import shapes
    from harness.tree import Primitive
    if self_intersecting > 0 and rng.random() < self_intersecting:
        kind, V, F = _self_intersecting_mesh(rng)
        R = _random_rotation(rng)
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
        from cases.models import load_model, normalize
        from cases.registry import Skip
        try:
            V, F = load_model(_MODELS[rng.integers(len(_MODELS))])
        except Skip:
            V, F = shapes.uv_sphere((0, 0, 0), 0.8, res, res // 2)
        else:
            V = normalize(V, 1.8)
    R = _random_rotation(rng)
    t = rng.uniform(-0.5, 0.5, 3)
    s = rng.uniform(0.7, 1.2)
    return Primitive(f"{kind}{name}", (V @ R.T) * s + t, F)


def random_tree(seed: int, min_leaves: int = 2, max_leaves: int = 10, use_models: bool = True,
                self_intersecting: float = 0.0):
    """The tree of one seed (deterministic); ``self_intersecting``: the probability of a
    self-intersecting leaf (0: the trees of earlier versions, seed for seed)."""
    from harness.tree import Complement, Difference, Intersection, Union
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


def _evaluate(evaluator: str, tree):
    from harness.registry import get_evaluator
    ev = get_evaluator(evaluator)
    ev.check_available()
    return ev.evaluate(tree)


def _compare(res, ref, tol: float) -> tuple[str, str, dict]:
    from harness.hausdorff import hausdorff
    from harness.mesh import bbox_diagonal, inspect_mesh
    a, b = inspect_mesh(res.V, res.F), inspect_mesh(ref.V, ref.F)
    info = {"tris": a.n_faces, "tris_ref": b.n_faces, "volume": a.volume, "volume_ref": b.volume,
            "unbounded": bool(res.unbounded), "unbounded_ref": bool(ref.unbounded)}
    if bool(res.unbounded) != bool(ref.unbounded):
        return "disagree", "unbounded flag differs", info
    if not (a.closed and a.oriented):
        return "disagree", f"output not closed/oriented ({a.boundary_edges} boundary, {a.unpaired_edges} unpaired edges)", info
    den = max(abs(a.volume), abs(b.volume))
    vrel = abs(a.volume - b.volume) / den if den > 0 else 0.0
    diag = bbox_diagonal(ref.V) if len(ref.V) else bbox_diagonal(res.V)
    d = hausdorff(res.V, res.F, ref.V, ref.F, n_face_samples=2000)
    hrel = d / diag if diag > 0 else (0.0 if d == 0 else float("inf"))
    info.update(volume_rel_diff=vrel, hausdorff_rel=hrel)
    if vrel > tol:
        return "disagree", f"volume differs by {vrel:.3g} (relative)", info
    if hrel > tol:
        return "disagree", f"Hausdorff distance {hrel:.3g} of the diagonal", info
    return "agree", "", info


def check_trees(seeds: list[int], evaluator: str, oracle: str, tol: float,
                use_models: bool, failures_dir: str | None,
                self_intersecting: float = 0.0) -> list[dict]:
    """Check several seeds in this process (run inside a worker). One dict per seed."""
    out = []
    for seed in seeds:
        tree = random_tree(seed, use_models=use_models, self_intersecting=self_intersecting)
        rec = {"seed": seed, "evaluator": evaluator, "oracle": oracle}
        if self_intersecting:
            rec["self_intersecting"] = self_intersecting
        from harness.tree import format_tree, primitives
        rec["tree"] = format_tree(tree)
        rec["n_primitives"] = len(primitives(tree))
        try:
            ref = _evaluate(oracle, tree)
        except Exception as exc:
            rec.update(verdict="oracle_failed", reason=f"{type(exc).__name__}: {exc}"[:500])
            out.append(rec)
            continue
        try:
            res = _evaluate(evaluator, tree)
        except Exception as exc:
            rec.update(verdict="error", reason=f"{type(exc).__name__}: {exc}"[:500])
            res = None
        if res is not None:
            verdict, reason, info = _compare(res, ref, tol)
            rec.update(verdict=verdict, reason=reason, **info)
        if rec["verdict"] != "agree" and failures_dir:
            _save_failure(Path(failures_dir), seed, evaluator, oracle, tree, res, ref, rec,
                          self_intersecting)
        out.append(rec)
    return out


def _save_failure(root: Path, seed, evaluator, oracle, tree, res, ref, rec,
                  self_intersecting: float = 0.0) -> None:
    from harness.treeio import save_mesh, save_tree
    d = root / f"random-{seed}-{evaluator}"
    d.mkdir(parents=True, exist_ok=True)
    save_tree(d / "tree.npz", tree)
    (d / "tree.txt").write_text(rec["tree"] + "\n")
    for tag, r in (("result", res), ("oracle", ref)):
        if r is not None:
            save_mesh(d / f"{tag}.npz", r.V, r.F, r.unbounded)
            import trimesh
            if len(r.F):
                trimesh.Trimesh(r.V, r.F, process=False).export(d / f"{tag}.obj")
    cmd = (f"csgbench random-trees --seed {seed} --count 1 --evaluator {evaluator} "
           f"--oracle {oracle} --out {d / 'rerun.jsonl'}"
           + (f" --self-intersecting {self_intersecting}" if self_intersecting else ""))
    (d / "command.txt").write_text(cmd + "\n")
    (d / "record.json").write_text(json.dumps(rec, indent=1, default=str))


def run_random_trees(count: int, seed: int, evaluator: str, oracle: str, out: Path,
                     **kwargs) -> dict:
    """Judge ``count`` seeded random trees; the one writer of ``out`` meanwhile (its lock)."""
    from harness.records import exclusive_records
    with exclusive_records(out):
        return _run_random_trees(count, seed, evaluator, oracle, Path(out), **kwargs)


def _run_random_trees(count: int, seed: int, evaluator: str, oracle: str, out: Path,
                      tol: float = 1e-9, jobs: int = 1, batch: int = 20, timeout_s: float = 600,
                      use_models: bool = True, resume: bool = False,
                      progress: bool = True, self_intersecting: float = 0.0) -> dict:
    from concurrent.futures import ThreadPoolExecutor, as_completed
    from harness.isolation import run_isolated
    from harness.machine import git_commit, library_versions, machine_info
    from harness.records import RANDOM_TREE_FIELDS, append_record, complete_record, read_records

    out = Path(out)
    failures = out.parent / "failures"
    done = set()
    if resume:
        done = {(r["seed"], r["evaluator"]) for r in read_records(out) if r.get("kind") == "random_tree"}
    seeds = [s for s in range(seed, seed + count) if (s, evaluator) not in done]
    env = {"machine": machine_info(), "libs": library_versions(), "git_commit": git_commit()}
    counts: dict[str, int] = {}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(seeds), unit="tree", desc="random trees")

    def write(rec: dict) -> None:
        rec = {"kind": "random_tree", **rec, "tol": tol, **env,
               "timestamp": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        append_record(out, complete_record(rec, RANDOM_TREE_FIELDS))
        counts[rec["verdict"]] = counts.get(rec["verdict"], 0) + 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(" ".join(f"{k}={v}" for k, v in sorted(counts.items())))

    def run_batch(chunk: list[int]) -> None:
        kw = dict(evaluator=evaluator, oracle=oracle, tol=tol, use_models=use_models,
                  failures_dir=str(failures), self_intersecting=self_intersecting)
        o = run_isolated("harness.random_trees:check_trees", dict(seeds=chunk, **kw),
                         timeout_s=timeout_s * len(chunk))
        if o.status == "ok":
            for rec in o.result:
                write(rec)
            return
        if len(chunk) == 1:  # this tree crashed or hung a worker
            write({"seed": chunk[0], "evaluator": evaluator, "oracle": oracle,
                   "verdict": "error", "reason": f"worker {o.status}: {o.error}"})
            return
        for s in chunk:  # pin the failure on its tree
            run_batch([s])

    chunks = [seeds[i:i + batch] for i in range(0, len(seeds), batch)]
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for f in as_completed([pool.submit(run_batch, c) for c in chunks]):
            f.result()
    if bar is not None:
        bar.close()
    return counts


def add_parser(sub) -> None:
    p = sub.add_parser("random-trees", help="seeded random trees against an exact oracle")
    p.add_argument("--count", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="first seed")
    p.add_argument("--evaluator", default="ncsg",
                   help="evaluator names, comma-separated, or 'all' (each checked in turn)")
    p.add_argument("--oracle", default="cgal-nef")
    p.add_argument("--tol", type=float, default=1e-9)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--batch", type=int, default=20, help="trees per worker process")
    p.add_argument("--timeout", type=float, default=600, help="seconds per tree")
    p.add_argument("--no-models", action="store_true", help="generated shapes only")
    p.add_argument("--self-intersecting", type=float, default=0.0, metavar="P",
                   help="probability of a self-intersecting leaf (winding-number solid; "
                        "use --oracle libigl-nary)")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--out", type=Path, default=Path("results/random_trees.jsonl"))
    p.set_defaults(fn=_cmd)


def _cmd(args) -> int:
    from harness.selection import UsageError, check_out_path, select_evaluators
    # every name checked before any tree or oracle is computed
    evaluators = select_evaluators(args.evaluator)
    oracles = select_evaluators(args.oracle, what="oracle")
    if len(oracles) != 1:
        raise UsageError(f"--oracle takes one evaluator name, got {args.oracle!r}")
    oracle = oracles[0]
    check_out_path(args.out)
    bad = 0
    for ev in evaluators:
        counts = run_random_trees(args.count, args.seed, ev, oracle, args.out,
                                  tol=args.tol, jobs=args.jobs, batch=args.batch,
                                  timeout_s=args.timeout, use_models=not args.no_models,
                                  resume=args.resume, progress=not args.no_progress,
                                  self_intersecting=args.self_intersecting)
        total = sum(counts.values())
        print(f"{ev} vs {oracle}, seeds {args.seed}..{args.seed + args.count - 1}: "
              + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + f" (of {total} new)")
        bad += counts.get("disagree", 0) + counts.get("error", 0)
    if bad:
        print(f"failures saved under {args.out.parent / 'failures'}")
    return 1 if bad else 0
