"""Seeded random CSG trees checked against an exact oracle: ``csgbench random-trees``.

Each seed gives one tree of 2 to 10 primitives (spheres, boxes, cylinders, tori at a few
resolutions, and clean real models when the models folder has them) under random rigid
transforms and scales, joined by random operators (n-ary union and intersection,
difference, complement). ``--self-intersecting P`` makes each leaf, with probability P, a
closed mesh that intersects itself (a squeezed torus, a tube along a self-crossing or doubled
curve, two or three overlapping shapes in one mesh: ``csgbench.cases.self_intersecting``), whose solid
is where its winding number is positive; use an oracle that takes them (``libigl-nary``).
The evaluator under test and the oracle (default ``cgal-nef``)
evaluate it; the verdict is ``agree`` when both succeed with the same unbounded flag, both
outputs closed and oriented, and the relative volume difference and Hausdorff distance of
:func:`csgbench.harness.metrics.compare` (the oracle's output as the reference) within ``tol``. A
disagreement saves the tree and both results under
``<out dir>/failures/random-<seed>-<evaluator>/`` with the command that reproduces it.

The sweep is a task definition (:class:`RandomTreeTasks`) of the one engine,
:mod:`csgbench.harness.sweep`: trees are checked in batches inside one worker process (worker start-up
would otherwise dominate); a batch whose worker dies is checked again tree by tree, so a
crash is pinned on its tree and recorded as ``error``.
"""
from __future__ import annotations

import json
from pathlib import Path

from csgbench.cases.random_trees import random_tree
from csgbench.harness.records import RANDOM_TREE_FIELDS
from csgbench.harness.sweep import Call, Sweep, SweepOptions, TaskDefinition, failure_folder

__all__ = ["random_tree", "check_trees", "run_random_trees", "RandomTreeTasks", "add_parser"]

def _evaluate(evaluator: str, tree):
    from csgbench.harness.registry import get_evaluator
    ev = get_evaluator(evaluator)
    ev.check_available()
    return ev.evaluate(tree)


def _compare(res, ref, tol: float) -> tuple[str, str, dict]:
    from csgbench.harness.mesh import inspect_mesh
    from csgbench.harness.metrics import compare
    a, b = inspect_mesh(res.V, res.F), inspect_mesh(ref.V, ref.F)
    info = {"tris": a.n_faces, "tris_ref": b.n_faces, "volume": a.volume, "volume_ref": b.volume,
            "unbounded": bool(res.unbounded), "unbounded_ref": bool(ref.unbounded)}
    if bool(res.unbounded) != bool(ref.unbounded):
        return "disagree", "unbounded flag differs", info
    if not (a.closed and a.oriented):
        return "disagree", f"output not closed/oriented ({a.boundary_edges} boundary, {a.unpaired_edges} unpaired edges)", info
    d = compare(res, ref, samples=2000)
    vrel, hrel = d["volume_rel_diff"], d["hausdorff_rel"]
    info.update(volume_rel_diff=vrel, hausdorff_rel=hrel)
    if vrel > tol:
        return "disagree", f"volume differs by {vrel:.3g} (relative)", info
    if hrel > tol:
        return "disagree", f"Hausdorff distance {hrel:.3g} of the diagonal", info
    return "agree", "", info


def check_trees(seeds: list[int], evaluator: str, oracle: str, tol: float,
                use_models: bool, failures_dir: str | None,
                self_intersecting: float = 0.0) -> dict:
    """Check several seeds in this process (run inside a worker): ``{"records": [...]}``,
    one per seed."""
    out = []
    for seed in seeds:
        tree = random_tree(seed, use_models=use_models, self_intersecting=self_intersecting)
        rec = {"kind": "random_tree", "seed": seed, "evaluator": evaluator, "oracle": oracle,
               "tol": tol}
        if self_intersecting:
            rec["self_intersecting"] = self_intersecting
        from csgbench.harness.tree import format_tree, primitives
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
    return {"records": out}


def _save_failure(root: Path, seed, evaluator, oracle, tree, res, ref, rec,
                  self_intersecting: float = 0.0) -> None:
    from csgbench.harness.treeio import save_mesh, save_tree, write_obj
    d = failure_folder(root, f"random-{seed}-{evaluator}")
    save_tree(d / "tree.npz", tree)
    (d / "tree.txt").write_text(rec["tree"] + "\n")
    for tag, r in (("result", res), ("oracle", ref)):
        if r is not None:
            save_mesh(d / f"{tag}.npz", r.V, r.F, r.unbounded)
            if len(r.F):
                write_obj(d / f"{tag}.obj", r.V, r.F)
    cmd = (f"csgbench random-trees --seed {seed} --count 1 --evaluator {evaluator} "
           f"--oracle {oracle} --out {d / 'rerun.jsonl'}"
           + (f" --self-intersecting {self_intersecting}" if self_intersecting else ""))
    (d / "command.txt").write_text(cmd + "\n")
    (d / "record.json").write_text(json.dumps(rec, indent=1, default=str))


class RandomTreeTasks(TaskDefinition):
    """The random-tree sweep's tasks: one seed each, for one evaluator and oracle."""
    kind = "random_tree"
    fields = RANDOM_TREE_FIELDS
    unit = "tree"
    desc = "random trees"
    shared_fs = True  # the workers write the failure folders

    def __init__(self, evaluator: str, oracle: str, tol: float, batch: int, timeout_s: float,
                 use_models: bool, self_intersecting: float, failures: Path) -> None:
        self.evaluator, self.oracle, self.tol = evaluator, oracle, tol
        self.batch, self.timeout_s = max(1, int(batch)), timeout_s
        self.kw = dict(evaluator=evaluator, oracle=oracle, tol=tol, use_models=use_models,
                       failures_dir=str(failures), self_intersecting=self_intersecting)
        self.counts: dict[str, int] = {}

    def key(self, item) -> tuple:
        return (item["seed"], item["evaluator"]) if isinstance(item, dict) else \
            (item, self.evaluator)

    def batches(self, todo: list[int]) -> list[list[int]]:
        return [todo[i:i + self.batch] for i in range(0, len(todo), self.batch)]

    def batch_call(self, seeds: list[int]) -> Call:
        return Call("csgbench.harness.random_trees:check_trees", dict(seeds=seeds, **self.kw),
                    timeout_s=self.timeout_s * len(seeds))

    def failed(self, seed: int, outcome) -> dict:
        return {"kind": "random_tree", "seed": seed, "evaluator": self.evaluator,
                "oracle": self.oracle, "tol": self.tol, "verdict": "error",
                "reason": f"worker {outcome.status}: {outcome.error}"}

    def postfix(self, rec: dict) -> str:
        self.counts[rec["verdict"]] = self.counts.get(rec["verdict"], 0) + 1
        return " ".join(f"{k}={v}" for k, v in sorted(self.counts.items()))


def run_random_trees(count: int, seed: int, evaluator: str, oracle: str, out: Path,
                     tol: float = 1e-9, jobs: int = 1, batch: int = 20, timeout_s: float = 600,
                     use_models: bool = True, resume: bool = False, progress: bool = True,
                     self_intersecting: float = 0.0, executor: str = "local",
                     scheduler: str | None = None) -> dict:
    """Judge ``count`` seeded random trees; the verdicts' counts of the new records."""
    options = SweepOptions(out=Path(out), jobs=jobs, executor=executor, scheduler=scheduler,
                           resume=resume, progress=progress)
    tasks = RandomTreeTasks(evaluator, oracle, tol, batch, timeout_s, use_models,
                            self_intersecting, Path(out).parent / "failures")
    counts: dict[str, int] = {}
    for rec in Sweep(tasks, options).run(range(seed, seed + count)):
        counts[rec["verdict"]] = counts.get(rec["verdict"], 0) + 1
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
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="where the batches run (dask: its workers must share the results "
                        "folder, for the failure folders)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (--executor dask)")
    p.add_argument("--out", type=Path, default=Path("results/random_trees.jsonl"))
    p.set_defaults(fn=_cmd)


def _cmd(args) -> int:
    from csgbench.harness.selection import UsageError, check_out_path, select_evaluators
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
                                  self_intersecting=args.self_intersecting,
                                  executor=args.executor, scheduler=args.scheduler)
        total = sum(counts.values())
        print(f"{ev} vs {oracle}, seeds {args.seed}..{args.seed + args.count - 1}: "
              + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + f" (of {total} new)")
        bad += counts.get("disagree", 0) + counts.get("error", 0)
    if bad:
        print(f"failures saved under {args.out.parent / 'failures'}")
    return 1 if bad else 0
