"""`csgbench`: list cases and evaluators, run sweeps, write reports, run identity sweeps."""
from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from .cluster_tls import add_tls_option, use_tls

__all__ = ["main"]


def _cpus(text: str | None) -> list[int] | None:
    if not text:
        return None
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def _add_run_options(p: argparse.ArgumentParser, defaults_from_suite: bool = False) -> None:
    p.add_argument("--evaluator", action="append", default=None,
                   help="evaluator names, comma-separated or repeated, or 'all' (default: all)")
    p.add_argument("--repeat", type=int, default=None, help="timed repeats per (case, evaluator)")
    p.add_argument("--timeout", type=float, default=None, help="per-run time limit in seconds")
    p.add_argument("--mem-limit", type=float, default=None, help="per-run resident memory cap in MB")
    p.add_argument("--jobs", type=int, default=1,
                   help="runs at once (default 1: timings of parallel runs disturb each other)")
    p.add_argument("--threads", type=int, default=None,
                   help="threads for evaluators that take a thread count (default: theirs)")
    p.add_argument("--cpus", default=None, help="CPU affinity of each worker, e.g. 0 or 0-1")
    p.add_argument("--warmup", type=int, default=1,
                   help="untimed warm-up evaluations per run (skipped when one takes over 5 s)")
    p.add_argument("--repeat-budget", type=float, default=None,
                   help="start no further repeat of a (case, evaluator) once its repeats took "
                        "this many seconds in all")
    p.add_argument("--keep-meshes", choices=("first", "all", "none"), default="first")
    p.add_argument("--no-reference", action="store_true", help="skip the Hausdorff reference")
    p.add_argument("--reference-timeout", type=float, default=None,
                   help="time limit of each reference run in seconds (default: --timeout)")
    p.add_argument("--resume", action="store_true", help="skip runs already in --out")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume: run again the runs that failed by a crash or a lost worker")
    p.add_argument("--executor", choices=("local", "dask"), default="local")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (with --executor dask)")
    add_tls_option(p)
    p.add_argument("--out", required=True, type=Path, help="results file (JSON Lines, appended)")
    p.add_argument("--no-progress", action="store_true")


def _settings(args, suite=None):
    from .runner import RunSettings
    from .selection import check_out_path
    use_tls(args)
    return RunSettings(
        out=check_out_path(args.out),
        repeat=args.repeat if args.repeat is not None else (suite.repeat if suite else 1),
        timeout_s=args.timeout if args.timeout is not None else (suite.timeout_s if suite else 600.0),
        mem_limit_mb=args.mem_limit if args.mem_limit is not None else (suite.mem_limit_mb if suite else None),
        repeat_budget_s=(args.repeat_budget if args.repeat_budget is not None
                         else (suite.repeat_budget_s if suite else None)),
        jobs=args.jobs, threads=args.threads, cpus=_cpus(args.cpus), warmup=args.warmup,
        resume=args.resume, retry_failed=args.retry_failed, keep_meshes=args.keep_meshes,
        reference=not args.no_reference and (suite.reference if suite else True),
        reference_timeout_s=args.reference_timeout,
        executor=args.executor, scheduler=args.scheduler)


def _print_summary(records: list[dict]) -> None:
    if not records:
        print("no new runs")
        return
    import pandas as pd
    df = pd.DataFrame.from_records(records)
    cols = [c for c in ("case_spec", "evaluator", "status", "wall_s", "peak_mem_mb", "tris_out",
                        "hausdorff_rel") if c in df]
    g = df[cols].groupby(["case_spec", "evaluator"], sort=False).agg(
        status=("status", lambda s: ",".join(sorted(set(s)))),
        wall_s=("wall_s", "median"), peak_mem_mb=("peak_mem_mb", "median"),
        tris_out=("tris_out", "max"), hausdorff_rel=("hausdorff_rel", "max"))
    with pd.option_context("display.width", 160, "display.max_rows", 500):
        print(g.to_string(float_format=lambda x: f"{x:.4g}"))
    bad = df[df["status"] != "ok"]
    for _, r in bad.iterrows():
        print(f"  {r['evaluator']} on {r['case_spec']}: {r['status']}: {str(r.get('error'))[:200]}")


def cmd_list(args) -> int:
    from csgbench.cases import CASES
    from .isolation import run_isolated
    cases = [{"name": c.name, "description": c.description,
              "params": {k: {"default": d, "help": h} for k, (d, _, h) in c.params.items()}}
             for c in CASES.values()]
    out = run_isolated("csgbench.harness.registry:describe_all", {}, timeout_s=300)
    if out.status == "ok":
        evaluators = out.result
    else:
        evaluators = [{"name": "?", "available": False, "reason": f"listing failed: {out.error}"}]
    if args.json:
        print(json.dumps({"cases": cases, "evaluators": evaluators}, indent=1, default=str))
        return 0
    print("cases:")
    for c in cases:
        ps = ", ".join(f"{k}={v['default']}" for k, v in c["params"].items())
        print(f"  {c['name']}:{ps}" if ps else f"  {c['name']}")
        if c["description"]:
            print(f"      {c['description']}")
    print("evaluators:")
    for e in evaluators:
        caps = ",".join(k for k, v in (e.get("capabilities") or {}).items() if v)
        state = f"available {e.get('version', '')}" if e.get("available") else f"UNAVAILABLE: {e.get('reason')}"
        print(f"  {e['name']:<14} {state}  [{caps}]")
    return 0


def cmd_run(args) -> int:
    from .runner import run_sweep
    if not args.case:
        print("csgbench run: give at least one --case", file=sys.stderr)
        return 2
    recs = run_sweep(args.case, args.evaluator or ["all"], _settings(args),
                     progress=not args.no_progress)
    _print_summary(recs)
    print(f"results appended to {args.out}")
    return 0


def cmd_bench(args) -> int:
    from .runner import run_sweep
    from .suites import SUITES
    name = args.suite or ("full" if args.full else "default")
    suite = SUITES[name]
    print(f"csgbench bench ({name}): {suite.description}")
    settings = _settings(args, suite)
    recs = []
    for cases, evaluators in suite.plan(args.evaluator):
        recs += run_sweep(cases, evaluators, settings, progress=not args.no_progress)
    _print_summary(recs)
    print(f"results appended to {args.out}")
    return 0


def cmd_report(args) -> int:
    from .report import build_report
    from .selection import UsageError
    missing = [p for p in args.results if not Path(p).is_file()]
    if missing:
        raise UsageError(f"results file {missing[0]!r} not found")
    written = build_report([Path(p) for p in args.results], args.out,
                           commands=[" ".join(["csgbench"] + sys.argv[1:])])
    for kind, path in sorted(written.items()):
        print(f"  {kind}: {path}")
    return 0



def cmd_compare(args) -> int:
    """0, or 1 with --fail-on-regression when something got slower; 2 on a user error."""
    from .compare import CompareError, compare_files
    from .compare_render import render
    evaluators = [e for v in (args.evaluator or []) for e in v.split(",") if e]
    try:
        cmp = compare_files(args.results, base_commit=args.base_commit,
                            new_commit=args.new_commit, metric=args.metric,
                            threshold=args.threshold, evaluators=evaluators or None)
    except CompareError as e:
        print(f"csgbench compare: {e}", file=sys.stderr)
        return 2
    text = render(cmp, args.format)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
        print(f"comparison written to {args.out}\nSummary: {cmp.summary()}")
    else:
        print(text, end="")
    return 1 if args.fail_on_regression and cmp.has_regression else 0


def _add_compare_parser(sub) -> None:
    from .compare import DEFAULT_THRESHOLD, METRICS
    p = sub.add_parser("compare", help="new / base ratio of medians per (case, evaluator), "
                                       "with a bootstrap interval and a verdict")
    p.add_argument("results", nargs="+", metavar="FILE",
                   help="BASE.jsonl NEW.jsonl, or one file with --base-commit and --new-commit")
    p.add_argument("--evaluator", action="append", default=None,
                   help="only these evaluators, comma-separated or repeated")
    p.add_argument("--metric", choices=list(METRICS), default="wall",
                   help="; ".join(f"{k}: {m.label}" for k, m in METRICS.items()))
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                   help="a change counts when its whole interval lies beyond this ratio "
                        "(or below its inverse); default %(default)s")
    p.add_argument("--fail-on-regression", action="store_true",
                   help="exit 1 when a case got significantly slower or lost ok repeats")
    p.add_argument("--base-commit", default=None, help="only the base records of this commit")
    p.add_argument("--new-commit", default=None, help="only the new records of this commit")
    p.add_argument("--format", choices=("text", "md", "html"), default="text")
    p.add_argument("--out", type=Path, default=None, help="write here instead of printing")
    p.set_defaults(fn=cmd_compare)

def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    ap = argparse.ArgumentParser(prog="csgbench", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="cases with their parameters; evaluators with availability")
    p.add_argument("--json", action="store_true")
    p.set_defaults(fn=cmd_list)

    p = sub.add_parser("run", help="run cases with evaluators, appending records")
    p.add_argument("--case", action="append", default=[], help="case spec name:key=value,...")
    _add_run_options(p)
    p.set_defaults(fn=cmd_run)

    p = sub.add_parser("bench", help="the default benchmark suite (--full: the papers' scale)")
    p.add_argument("--full", action="store_true", help="the papers' scale (--suite full)")
    from .suites import SUITES
    p.add_argument("--suite", choices=sorted(SUITES), default=None,
                   help="a named suite: " + "; ".join(f"{k}: {v.description}"
                                                     for k, v in SUITES.items()))
    _add_run_options(p)
    p.set_defaults(fn=cmd_bench)

    p = sub.add_parser("report", help="tables, figures and index.html from results files")
    p.add_argument("results", nargs="+", help="JSON Lines results files")
    p.add_argument("--out", type=Path, default=Path("reports"))
    p.set_defaults(fn=cmd_report)
    _add_compare_parser(sub)

    try:
        from .identities.cli import add_parser as add_identities
        add_identities(sub)
    except ImportError:
        pass
    from .random_trees import add_parser as add_random_trees
    add_random_trees(sub)
    try:
        from .distributed import add_cluster_parser
        add_cluster_parser(sub)
    except ImportError:
        pass

    args = ap.parse_args(argv)
    from .records import RecordsBusy
    from .selection import UsageError
    try:
        return int(args.fn(args) or 0)
    except (UsageError, RecordsBusy) as exc:  # a bad name, spec, tree text or path, or a
        # results file another process writes: one line, no traceback
        print(f"csgbench {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
