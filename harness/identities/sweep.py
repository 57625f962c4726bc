"""Boolean-identity sweeps: every (law, family, seed, evaluator) judged, one record each.

For each task both sides of the law are evaluated as trees by the evaluator
(:func:`csgbench.harness.measure.evaluate_job` on a saved tree file), then compared
(:func:`csgbench.harness.metrics.compare_files`). Records are appended to the JSON Lines file as
verdicts finish; ``resume`` skips verdicts already there.

Caching, so that thousands of verdicts are practical on 2 cores: the operand set of a
``(family, seed)`` is generated once and saved; each side's tree file is saved once and
shared by all evaluators; each side's result is saved once per evaluator and reused by every
law with the same side (``P ∪ Q`` is a side of two laws, ``P`` of four). All of it lives in
``<out stem>.work/`` (deleted at the end of a complete sweep unless ``keep_work``; kept, and
reused, when a sweep is killed and resumed).

Every ``fail`` and ``error`` leaves ``<out dir>/failures/<id>/`` with the operands and both
results as OBJ files, the trees (npz and text), the record, and the exact command that
reproduces the verdict.

The sweep is a task definition (:class:`IdentityTasks`) of the one engine,
:mod:`csgbench.harness.sweep`: the verdicts of one ``(family, seed, evaluator)`` — every law over one
operand set, whose sides overlap — are judged in one worker (:func:`judge_batch`; starting a
worker costs more than evaluating the small operands), each distinct side evaluated once.
A batch that crashes, hangs past the time limit or exceeds the memory cap is judged again
verdict by verdict by :func:`run_identity_task`, each side in its own worker, so the crash or
hang is pinned on its side and recorded as ``error``; the sides the batch had finished are
reused from the cache. Locally or on a Dask cluster alike (whose workers must share the
work folder with the client, as the local cluster does).
"""
from __future__ import annotations

import functools
import hashlib
import itertools
import tempfile
import json
import logging
import os
import re
import shlex
import shutil
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from csgbench.harness.atomic import atomic_write, file_lock
from csgbench.harness.isolation import IsolatedOutcome, run_isolated
from csgbench.harness.machine import git_commit, library_versions
from csgbench.harness.measure import exact_self_intersection_test
from csgbench.harness.records import IDENTITY_FIELDS, _jsonable
from csgbench.harness.selection import select_evaluators
from csgbench.harness.sweep import Call, Sweep, SweepOptions, TaskDefinition, failure_folder
from csgbench.harness.tree import format_tree, map_leaves, primitives
from csgbench.harness.treeio import load_mesh, save_tree, write_obj

from .laws import CONSTANTS, LAWS, select_laws
from csgbench.cases.operands import FAMILIES, NAMES, GenContext, OperandSet, generate, select_families
from .verdict import SideOutcome, classify_side, constant_side, judge

__all__ = ["IdentitySettings", "IdentityTasks", "run_identities", "run_identity_task",
           "judge_batch", "identity_key", "describe_evaluators", "failure_id"]

log = logging.getLogger("csgbench")


@dataclass
class IdentitySettings:
    """How to run an identity sweep (the CLI's options)."""
    out: Path
    laws: list[str] = field(default_factory=lambda: list(LAWS))
    families: list[str] = field(default_factory=lambda: ["primitives"])
    evaluators: list[str] = field(default_factory=lambda: ["all"])
    seed: int = 1
    count: int = 1
    tol: float = 1e-9
    timeout_s: float | None = 300.0
    mem_limit_mb: float | None = None
    jobs: int = 1
    resume: bool = False
    executor: str = "local"
    scheduler: str | None = None
    cumulative_baseline: str = "libigl-nary"
    max_model_faces: int = 20000
    samples: int = 2000
    keep_work: bool = False
    #: judge the verdicts of one (family, seed, evaluator) in one worker (judge_batch);
    #: False gives every side and every comparison its own worker
    batch: bool = True


def identity_key(rec: dict) -> tuple:
    """What identifies a verdict for ``--resume``."""
    return ("identity", rec.get("law"), rec.get("family"), int(rec.get("seed", -1)),
            rec.get("evaluator"))


def describe_evaluators(names: list[str]) -> dict:
    """Availability and capabilities of the evaluators (run in a worker: imports libraries)."""
    from dataclasses import asdict
    from csgbench.harness.registry import describe
    return {n: asdict(describe(n)) for n in names}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def failure_id(task: dict) -> str:
    return f"{task['law']}.{task['family']}.s{task['seed']}.{_slug(task['evaluator'])}"


# ---------------------------------------------------------------- file caches with locks
# (file_lock: the batches of one operand set run at once, in separate worker processes)


def _gen_context(config: dict) -> GenContext:
    return GenContext(models_dir=config.get("models_dir"),
                      max_model_faces=int(config.get("max_model_faces", 20000)),
                      cumulative_evaluator=config.get("cumulative_baseline", "libigl-nary"),
                      timeout_s=config.get("timeout_s"), mem_limit_mb=config.get("mem_limit_mb"),
                      scratch=str(Path(config["work"]) / "scratch"),
                      self_intersection_test=exact_self_intersection_test(),
                      evaluate=functools.partial(_evaluate_in_worker, config))


def _evaluate_in_worker(config: dict, tree, evaluator: str):
    """``(V, F, unbounded)`` of ``tree`` evaluated by ``evaluator`` in a worker of its own (the
    operands' :attr:`csgbench.cases.operands.GenContext.evaluate`); ``RuntimeError`` saying why not."""
    scratch = Path(config["work"]) / "scratch"
    scratch.mkdir(parents=True, exist_ok=True)
    fd, tf = tempfile.mkstemp(dir=scratch, suffix=".tree.npz")
    os.close(fd)
    mf = tf.replace(".tree.npz", ".mesh.npz")
    try:
        save_tree(tf, tree)
        out = run_isolated("csgbench.harness.measure:evaluate_job",
                           {"job": {"tree_file": tf}, "evaluator": evaluator, "warmup": 0,
                            "save_mesh_path": mf},
                           timeout_s=config.get("timeout_s"), mem_limit_mb=config.get("mem_limit_mb"))
        rec = out.result or {}
        if out.status != "ok" or rec.get("status") != "ok":
            raise RuntimeError(out.error if out.status != "ok"
                               else f"{rec.get('status')}: {rec.get('error')}")
        return load_mesh(mf)
    finally:
        for f in (tf, mf):
            if os.path.exists(f):
                os.remove(f)


def operand_set(family: str, seed: int, config: dict) -> OperandSet:
    """The operand set of ``(family, seed)``: loaded when saved, else generated and saved."""
    path = Path(config["work"]) / "operands" / family / f"s{seed}.npz"
    with file_lock(path):
        if path.exists():
            try:
                return OperandSet.load(path)
            except Exception:  # a truncated file of a killed run: make it again
                log.warning("operand file %s unreadable; regenerating", path)
        ops = generate(family, seed, _gen_context(config))
        ops.save(path)
        return ops


def _tree_file(tree, family: str, seed: int, config: dict) -> tuple[str, str]:
    """The saved tree file of a side (shared by all evaluators) and its text."""
    text = format_tree(tree)
    h = hashlib.sha1(text.encode()).hexdigest()[:16]
    path = Path(config["work"]) / "trees" / family / f"s{seed}" / f"{h}.npz"
    with file_lock(path):
        if not path.exists():
            atomic_write(path, lambda tmp: save_tree(tmp, tree))
    return str(path), text


def _side(tree, family: str, seed: int, evaluator: str, config: dict) -> dict:
    """Evaluate one side in a worker, or reuse the cached result of the same tree."""
    tree_path, text = _tree_file(tree, family, seed, config)
    h = Path(tree_path).stem
    d = Path(config["work"]) / "sides" / family / f"s{seed}" / _slug(evaluator)
    meta_path, mesh_path = d / f"{h}.json", d / f"{h}.npz"
    with file_lock(meta_path):
        if meta_path.exists():
            try:
                return json.loads(meta_path.read_text())
            except json.JSONDecodeError:
                pass
        d.mkdir(parents=True, exist_ok=True)
        kwargs = {"job": {"tree_file": tree_path}, "evaluator": evaluator, "threads": None,
                  "warmup": 0, "save_mesh_path": str(mesh_path)}
        if config.get("in_process"):  # inside a batch worker (see .batch): already isolated
            out = _call_here("csgbench.harness.measure:evaluate_job", kwargs)
        else:
            out = run_isolated("csgbench.harness.measure:evaluate_job", kwargs,
                               timeout_s=config.get("timeout_s"),
                               mem_limit_mb=config.get("mem_limit_mb"))
        res = {"tree_file": tree_path, "tree": text, "iso_status": out.status,
               "iso_error": out.error, "measured": out.result,
               "mesh": str(mesh_path) if mesh_path.exists() else None,
               "elapsed_s": out.elapsed_s, "stderr_tail": out.stderr_tail[-2000:]}
        atomic_write(meta_path, lambda tmp: tmp.write_text(json.dumps(_jsonable(res))))
        return res


def _call_here(call: str, kwargs: dict):
    """Call ``module:function`` in this process, with :func:`run_isolated`'s outcome type."""
    import importlib
    from csgbench.harness.isolation import IsolatedOutcome
    mod, fn = call.split(":")
    t0 = time.perf_counter()
    try:
        result = getattr(importlib.import_module(mod), fn)(**kwargs)
    except MemoryError:
        return IsolatedOutcome("mle", error="MemoryError", elapsed_s=time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - what a worker would report as a failure
        return IsolatedOutcome("fail", error=f"{type(exc).__name__}: {exc}",
                               elapsed_s=time.perf_counter() - t0)
    return IsolatedOutcome("ok", result=result, elapsed_s=time.perf_counter() - t0)


def _compare_in_worker(config: dict) -> Callable[[str, str], dict]:
    """:func:`csgbench.harness.metrics.compare_files` of the two sides (lhs as the result), here in a
    batch worker, else in a worker of its own."""
    def compare(lhs_mesh: str, rhs_mesh: str) -> dict:
        kwargs = {"mesh": lhs_mesh, "reference_mesh": rhs_mesh,
                  "samples": int(config.get("samples", 2000))}
        if config.get("in_process"):
            out = _call_here("csgbench.harness.metrics:compare_files", kwargs)
        else:
            out = run_isolated("csgbench.harness.metrics:compare_files", kwargs,
                               timeout_s=config.get("timeout_s"),
                               mem_limit_mb=config.get("mem_limit_mb"))
        if out.status != "ok":
            raise RuntimeError(f"{out.status}: {out.error}")
        return out.result
    return compare


# ---------------------------------------------------------------- one task
def run_identity_task(task: dict, config: dict) -> dict:
    """Judge one law on one operand set with one evaluator; return its record.

    ``task``: ``law``, ``family``, ``seed``, ``evaluator``. ``config``: ``work`` (cache
    folder), ``failures`` (folder of failure folders), ``tol``, ``timeout_s``,
    ``mem_limit_mb``, ``caps`` (evaluator name -> capabilities dict), ``samples``,
    ``cumulative_baseline``, ``max_model_faces``, ``models_dir``. Never raises: a problem of
    the harness itself gives verdict ``error`` with ``harness_error`` set.
    """
    t0 = time.perf_counter()
    law, fam = LAWS[task["law"]], FAMILIES[task["family"]]
    rec: dict = {"kind": "identity", "id": uuid.uuid4().hex[:12], "law": law.id,
                 "identity": law.identity, "family": fam.name, "topology": fam.topology,
                 "seed": int(task["seed"]), "evaluator": task["evaluator"], "tol": config["tol"],
                 "law_unbounded": law.unbounded_on_bounded}
    try:
        _run(task, config, law, fam, rec)
    except Exception as exc:  # noqa: BLE001 - a harness bug must not stop the sweep
        rec.update(verdict="error", reason=f"harness error: {type(exc).__name__}: {exc}",
                   harness_error=traceback.format_exc(limit=12))
        try:
            _write_failure(task, config, rec, None, {}, {})
        except Exception:  # noqa: BLE001
            pass
    rec["task_s"] = time.perf_counter() - t0
    return rec


def _run(task: dict, config: dict, law, fam, rec: dict) -> None:
    ev, seed = task["evaluator"], int(task["seed"])
    opset = operand_set(fam.name, seed, config)
    if opset.skipped:
        rec.update(verdict="skipped", reason=opset.skipped, operands=[])
        return
    descs = {d["name"]: d for d in opset.describe()}
    rec["operands"] = [descs[n] for n in law.operands]
    caps = (config.get("caps") or {}).get(ev) or {}
    nodes = opset.nodes()
    trees = {w: law.side(w, nodes) for w in ("lhs", "rhs")}
    for w, t in trees.items():
        rec[f"{w}_tree"] = CONSTANTS[t] if isinstance(t, str) else format_tree(t)
    if fam.needs_capability and not caps.get(fam.needs_capability):
        rec.update(verdict="unsupported", checks_failed=[], unsupported_kind="operands",
                   reason=f"{ev} has no {fam.needs_capability} capability: the family's "
                          f"operands ({fam.name}) are not given to it",
                   lhs_status="unsupported", rhs_status="unsupported")
        return
    outcomes: dict[str, SideOutcome] = {}
    raw: dict[str, dict] = {}
    for w, t in trees.items():
        if isinstance(t, str):
            outcomes[w] = constant_side(t)
            continue
        r = _side(t, fam.name, seed, ev, config)
        raw[w] = r
        names = {p.name for p in primitives(t)}
        nm = [n for n in NAMES if n in names and (descs[n]["nonmanifold_edges"]
                                                   or descs[n]["nonmanifold_vertices"])]
        outcomes[w] = classify_side(r["iso_status"], r["iso_error"], r["measured"], caps, nm,
                                    r.get("mesh"))
    v = judge(outcomes["lhs"], outcomes["rhs"], config["tol"], _compare_in_worker(config))
    rec.update(v)
    for w, o in outcomes.items():
        rec[f"{w}_status"] = o.status
        rec[f"{w}_error"] = o.error
        rec[f"{w}_s"] = o.wall_s
        rec[f"{w}_tris"] = o.tris
        rec[f"{w}_unbounded"] = o.unbounded
        rec[f"{w}_closed"] = o.closed
        rec[f"{w}_oriented"] = o.oriented
        rec[f"{w}_volume"] = o.volume
        if o.defect:
            rec[f"{w}_input_defect"] = o.defect
    if rec["verdict"] == "unsupported":
        # "operands": an operand was refused; "tree": a side cannot be expressed
        rec["unsupported_kind"] = ("operands" if "rejected" in (rec["lhs_status"],
                                                                rec["rhs_status"]) else "tree")
    m = (raw.get("lhs") or raw.get("rhs") or {}).get("measured") or {}
    rec["evaluator_version"] = m.get("evaluator_version")
    if rec["verdict"] in ("fail", "error"):
        _write_failure(task, config, rec, opset, trees, raw)


# ---------------------------------------------------------------- failures in hand
def repro_argv(task: dict, config: dict, out: str) -> list[str]:
    """The ``csgbench identities`` command line that re-runs exactly this verdict."""
    argv = ["csgbench", "identities", "--laws", task["law"], "--family", task["family"],
            "--seed", str(task["seed"]), "--count", "1", "--evaluator", task["evaluator"],
            "--tol", repr(float(config["tol"]))]
    if config.get("timeout_s") is not None:
        argv += ["--timeout", f"{config['timeout_s']:g}"]
    if config.get("mem_limit_mb") is not None:
        argv += ["--mem-limit", f"{config['mem_limit_mb']:g}"]
    if task["family"] in ("cumulative",):
        argv += ["--cumulative-baseline", config.get("cumulative_baseline", "libigl-nary")]
    if task["family"] in ("models", "rotated_copy", "mixed"):
        argv += ["--max-model-faces", str(config.get("max_model_faces", 20000))]
    if int(config.get("samples", 2000)) != 2000:
        argv += ["--samples", str(config["samples"])]
    argv += ["--out", out, "--no-progress"]
    return argv


def _write_failure(task: dict, config: dict, rec: dict, opset: OperandSet | None,
                   trees: dict, raw: dict) -> None:
    folder = failure_folder(config["failures"], failure_id(task))
    argv = repro_argv(task, config, str((folder / "repro" / "identities.jsonl").resolve()))
    command = shlex.join(argv)
    rec["failure_dir"] = str(folder)
    rec["repro_command"] = command
    files: list[str] = []
    if opset is not None:
        for n in LAWS[task["law"]].operands:
            op = opset.operands[n]
            write_obj(folder / f"{n}.obj", op.V, op.F)
            files.append(f"{n}.obj: operand {n} ({op.kind}"
                         + {"node": "; the law uses its COMPLEMENT, ~" + n,
                            "mesh": "; stored INSIDE-OUT: it denotes the unbounded set"}
                         .get(op.flip or "", "") + ")")
    run_lines = []
    for w, t in trees.items():
        if isinstance(t, str):
            (folder / f"{w}_tree.txt").write_text(f"{CONSTANTS[t]} (constant side)\n")
            files.append(f"{w}_tree.txt: the {w} is the constant {CONSTANTS[t]}")
            continue
        (folder / f"{w}_tree.txt").write_text(format_tree(t) + "\n")
        r = raw.get(w) or {}
        if r.get("tree_file") and os.path.exists(r["tree_file"]):
            shutil.copyfile(r["tree_file"], folder / f"{w}_tree.npz")
        files.append(f"{w}_tree.txt, {w}_tree.npz: the {w} tree (text; npz with its meshes, "
                     f"csgbench.harness.treeio.load_tree)")
        if r.get("mesh") and os.path.exists(r["mesh"]):
            shutil.copyfile(r["mesh"], folder / f"{w}_result.npz")
            V, F, ub = load_mesh(r["mesh"])
            write_obj(folder / f"{w}_result.obj", V, F)
            files.append(f"{w}_result.obj, {w}_result.npz: the evaluator's {w} result "
                         f"({len(F)} triangles, unbounded={ub}; the flag is only in the npz)")
        if opset is not None:
            files_tree = format_tree(map_leaves(
                t, lambda p: type(p)(str((folder / f"{p.name}.obj").resolve()))))
            run_lines.append(shlex.join(["csgbench", "run", "--case", f"files:tree={files_tree}",
                                         "--evaluator", task["evaluator"], "--no-reference",
                                         "--out", str((folder / "repro" / f"{w}.jsonl")
                                                      .resolve())]))
    (folder / "record.json").write_text(json.dumps(_jsonable(rec), indent=1, ensure_ascii=False))
    (folder / "command.txt").write_text(command + "\n")
    (folder / "repro.json").write_text(json.dumps({"argv": argv}) + "\n")
    law = LAWS[task["law"]]
    lines = [
        f"csgbench identity {rec.get('verdict', '?').upper()}: {law.id}  ({law.identity})",
        "",
        f"evaluator : {task['evaluator']}",
        f"family    : {task['family']}  (seed {task['seed']})",
        f"lhs       : {rec.get('lhs_tree')}   -> {rec.get('lhs_status')}",
        f"rhs       : {rec.get('rhs_tree')}   -> {rec.get('rhs_status')}",
        f"reason    : {rec.get('reason')}",
        f"checks    : {', '.join(rec.get('checks_failed') or []) or '-'}",
        f"hausdorff_rel = {rec.get('hausdorff_rel')}, volume_rel_diff = "
        f"{rec.get('volume_rel_diff')}, tol = {config['tol']:g}",
        "",
        "Reproduce the verdict (from the repository, with the same models folder"
        + (f" CSGBENCH_MODELS={config.get('models_dir')}" if config.get("models_dir") else "")
        + (f"; the evaluator is named by path, so its module must be importable by the "
           f"workers, e.g. PYTHONPATH=<repo>" if ":" in task["evaluator"] else "")
        + "):",
        "",
        "    " + command,
        "",
        "Evaluate one side alone on the OBJ operands (a benchmark run; complements as in the "
        "tree; an operand used twice is read as two coincident primitives, 'P.obj' and "
        "'P.obj@2', so the command above is the exact reproduction):",
        "",
        *("    " + ln for ln in run_lines),
        "",
        "Files:",
        *("  " + f for f in files),
        "  record.json: the full verdict record; command.txt / repro.json: the command above",
        "",
        "OBJ files keep vertices to 17 digits (doubles round-trip exactly); an empty result "
        "is an OBJ without faces, and whether it is the empty set or all of space is the "
        "`unbounded` flag of the npz / record.",
    ]
    if rec.get("harness_error"):
        lines += ["", "Harness traceback:", rec["harness_error"]]
    (folder / "README.txt").write_text("\n".join(lines) + "\n")


# ---------------------------------------------------------------- the sweep
def _config(settings: IdentitySettings, caps: dict) -> dict:
    from csgbench.cases.models import models_dir
    out = Path(settings.out)
    work = Path(f"{out.with_suffix('')}.work")
    return {"work": str(work.resolve()), "failures": str((out.parent / "failures").resolve()),
            "tol": float(settings.tol), "timeout_s": settings.timeout_s,
            "mem_limit_mb": settings.mem_limit_mb, "caps": caps, "samples": settings.samples,
            "cumulative_baseline": settings.cumulative_baseline,
            "max_model_faces": settings.max_model_faces,
            "models_dir": str(models_dir())}


def plan_tasks(settings: IdentitySettings, evaluators: list[str]) -> list[dict]:
    """Tasks ordered so that one operand set's tasks run together (the cache stays warm)."""
    laws = select_laws(settings.laws)
    return [{"law": law, "family": f, "seed": s, "evaluator": e}
            for f, s in plan_cases(settings) for e in evaluators for law in laws]


def plan_cases(settings: IdentitySettings) -> list[tuple[str, int]]:
    """The ``count`` operand sets ``(family, seed)`` of a sweep, dealt round-robin over the
    families: case ``i`` is family ``i mod k`` with seed ``seed + i div k``. So every family
    gets its share of any count, and ``--family F --seed S --count 1`` is exactly case
    ``(F, S)`` of a larger sweep."""
    fams = select_families(settings.families)
    return [(fams[i % len(fams)], int(settings.seed) + i // len(fams))
            for i in range(int(settings.count))]


def _read_stamp(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None




# ---------------------------------------------------------------- the sweep's tasks
def group_tasks(tasks: list[dict]) -> list[list[dict]]:
    """Consecutive tasks of one ``(family, seed, evaluator)`` as one batch (order kept)."""
    key = lambda t: (t["family"], int(t["seed"]), t["evaluator"])  # noqa: E731
    return [list(g) for _, g in itertools.groupby(tasks, key=key)]


def judge_batch(tasks: list[dict], config: dict) -> dict:
    """Worker side: judge ``tasks`` here, one after the other; ``{"records": [...]}``."""
    cfg = dict(config, in_process=True)
    recs = [run_identity_task(t, cfg) for t in tasks]
    for r in recs:
        r["batch"] = len(tasks)
    return {"records": recs}


class IdentityTasks(TaskDefinition):
    """The identity sweep's tasks: ``{"law", "family", "seed", "evaluator"}`` each."""
    kind = "identity"
    fields = IDENTITY_FIELDS
    unit = "verdict"
    desc = "identities"
    shared_fs = True  # the work folder (operands, sides) and the failure folders

    def __init__(self, settings: IdentitySettings, config: dict) -> None:
        self.settings = settings
        self.config = config

    def key(self, item: dict) -> tuple:
        return identity_key(item)

    def batches(self, todo: list[dict]) -> list[list[dict]]:
        return group_tasks(todo) if self.settings.batch else [[t] for t in todo]

    def batch_call(self, tasks: list[dict]) -> Call:
        # a batch gets one worker's limits
        return Call("csgbench.harness.identities.sweep:judge_batch", {"tasks": tasks, "config": self.config},
                    timeout_s=self.config.get("timeout_s"),
                    mem_limit_mb=self.config.get("mem_limit_mb"))

    def alone(self, task: dict):
        return run_identity_task, (task, self.config)

    def failed(self, task: dict, outcome: IsolatedOutcome) -> dict:
        reason = outcome.error or f"task ended with status {outcome.status}"
        return {"kind": "identity", "id": None, "law": task["law"], "family": task["family"],
                "seed": int(task["seed"]), "evaluator": task["evaluator"],
                "tol": self.config.get("tol"), "verdict": "error", "reason": reason,
                "harness_error": reason}

    def postfix(self, rec: dict) -> str:
        return (f"{rec['law'][:22]} {rec['family'][:12]} s{rec['seed']} "
                f"{rec['evaluator'][:14]} {rec['verdict']}")


def run_identities(settings: IdentitySettings, progress: bool = True,
                   on_record: Callable[[dict], None] | None = None) -> list[dict]:
    """Run the sweep; return the new records (also appended to ``settings.out``)."""
    evaluators = select_evaluators(settings.evaluators)
    d = run_isolated("csgbench.harness.identities.sweep:describe_evaluators", {"names": evaluators},
                     timeout_s=300)
    if d.status != "ok":
        raise RuntimeError(f"cannot describe the evaluators: {d.error}")
    info = d.result
    usable = []
    for e in evaluators:
        if info[e]["available"]:
            usable.append(e)
        else:
            print(f"identities: skipping {e}: unavailable: {info[e]['reason']}")
    config = _config(settings, {e: info[e]["capabilities"] for e in usable})
    work = Path(config["work"])
    # The work folder caches operand trees and evaluated sides; they are reused by --resume
    # only if made by the same code and libraries (a fixed evaluator must not get its old
    # sides back).
    stamp_path = work / "code.json"
    stamp = {"git_commit": git_commit(), "libs": library_versions()}
    if work.exists() and (not settings.resume or _read_stamp(stamp_path) != stamp):
        if settings.resume:
            print(f"identities: {work} was made by other code or libraries; recomputing "
                  f"its cached sides")
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    atomic_write(stamp_path, lambda tmp: tmp.write_text(json.dumps(stamp, sort_keys=True)))
    options = SweepOptions(out=Path(settings.out), jobs=settings.jobs,
                           executor=settings.executor, scheduler=settings.scheduler,
                           resume=settings.resume, progress=progress)
    sweep = Sweep(IdentityTasks(settings, config), options, on_record)
    new = sweep.run(plan_tasks(settings, usable))
    if not settings.keep_work and work.exists():
        shutil.rmtree(work, ignore_errors=True)
    return new
