"""The ``csgbench identities`` subcommand (registered by :func:`add_parser`)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["add_parser", "cmd_identities"]

_HELP = ("Boolean-identity sweep (Barki 2015 Table 3): both sides of each law, over seeded "
         "operand families, by each evaluator in isolated workers; pass/fail/unsupported/"
         "error per verdict, failures kept with the command that reproduces them")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``identities`` on the CLI's subparsers."""
    p = subparsers.add_parser("identities", help=_HELP, description=_HELP)
    p.add_argument("--count", type=int, default=28,
                   help="operand sets (cases) in all, dealt round-robin over the families: "
                        "case i is family i mod k with seed SEED + i div k (default 28: two "
                        "per family of all 14)")
    p.add_argument("--seed", type=int, default=1, help="first seed of every family")
    p.add_argument("--laws", default="all", help="law ids, comma-separated, a group "
                   "(de_morgan), or all (default)")
    p.add_argument("--family", default="all", help="operand families, comma-separated, or "
                   "all (default); see --list")
    p.add_argument("--evaluator", action="append", default=None,
                   help="evaluator names (or module:Class), comma-separated or repeated, or "
                        "'all' (default)")
    p.add_argument("--tol", type=float, default=1e-9,
                   help="relative tolerance of the Hausdorff distance (of the bounding-box "
                        "diagonal) and of the volume difference (default 1e-9)")
    p.add_argument("--timeout", type=float, default=300.0, help="per-worker time limit, s")
    p.add_argument("--mem-limit", type=float, default=None, help="per-worker memory cap, MB")
    p.add_argument("--jobs", type=int, default=1, help="verdicts at once (threads, each "
                   "launching worker processes)")
    p.add_argument("--out", type=Path, default=Path("results/identities.jsonl"),
                   help="results file (JSON Lines, appended); failures go to "
                        "<its folder>/failures/")
    p.add_argument("--resume", action="store_true", help="skip verdicts already in --out")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--executor", choices=("local", "dask"), default="local")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (--executor dask)")
    p.add_argument("--cumulative-baseline", default="libigl-nary",
                   help="exact evaluator computing the cumulative family's first Booleans")
    p.add_argument("--max-model-faces", type=int, default=20000,
                   help="largest real model drawn by the model families (full resolution, "
                        "or decimated to 1000 / 3000 faces when at most this)")
    p.add_argument("--samples", type=int, default=2000,
                   help="random surface samples per mesh for the Hausdorff distance")
    p.add_argument("--keep-work", action="store_true",
                   help="keep <out stem>.work/ (operands, trees, side results) after the sweep")
    p.add_argument("--no-batch", action="store_true",
                   help="one worker per side and per comparison, instead of one worker per "
                        "(family, seed, evaluator) batch (slower; a batch that dies is judged "
                        "again this way anyway)")
    p.add_argument("--list", action="store_true", help="list the laws and families and exit")
    from csgbench.harness.cluster_tls import add_tls_option
    add_tls_option(p)
    p.set_defaults(fn=cmd_identities)
    return p


def _list() -> int:
    from .laws import LAWS
    from csgbench.cases.operands import FAMILIES
    print("laws:")
    for law in LAWS.values():
        print(f"  {law.id:<28} {law.identity}")
    print("families:")
    for f in FAMILIES.values():
        topo = f"  [Table 5: {f.topology}]" if f.topology else ""
        need = f"  [needs {f.needs_capability}]" if f.needs_capability else ""
        print(f"  {f.name:<22} {f.description}{topo}{need}")
    return 0


def cmd_identities(args) -> int:
    if args.list:
        return _list()
    from csgbench.harness.records import load_records
    from .laws import select_laws
    from csgbench.cases.operands import select_families
    from .summary import format_summary, identity_records, write_summary
    from .sweep import IdentitySettings, run_identities
    try:
        laws = select_laws(args.laws)
        families = select_families(args.family)
    except KeyError as exc:
        print(f"csgbench identities: {exc.args[0]}", file=sys.stderr)
        return 2
    if args.count < 1:
        print("csgbench identities: --count must be >= 1", file=sys.stderr)
        return 2
    from csgbench.harness.cluster_tls import use_tls
    use_tls(args)
    settings = IdentitySettings(
        out=args.out, laws=laws, families=families, evaluators=args.evaluator or ["all"],
        seed=args.seed, count=args.count, tol=args.tol, timeout_s=args.timeout,
        mem_limit_mb=args.mem_limit, jobs=args.jobs, resume=args.resume,
        executor=args.executor, scheduler=args.scheduler,
        cumulative_baseline=args.cumulative_baseline, max_model_faces=args.max_model_faces,
        samples=args.samples, keep_work=args.keep_work, batch=not args.no_batch)
    try:
        new = run_identities(settings, progress=not args.no_progress)
    except (RuntimeError, ValueError) as exc:  # e.g. --executor dask without a scheduler
        print(f"csgbench identities: {exc}", file=sys.stderr)
        return 2
    df = identity_records(load_records(args.out))
    print(format_summary(df))
    bad = [r for r in new if r.get("verdict") in ("fail", "error")]
    if bad:
        print(f"\n{len(bad)} new failing verdicts; each in hand under "
              f"{Path(args.out).parent / 'failures'}/:")
        for r in bad[:20]:
            print(f"  {r['verdict']:<5} {r['law']} {r['family']} s{r['seed']} {r['evaluator']}: "
                  f"{str(r.get('reason'))[:120]}")
        if len(bad) > 20:
            print(f"  ... and {len(bad) - 20} more")
    written = write_summary(df, args.out)
    print(f"\n{len(new)} new verdicts appended to {args.out}; tables: "
          f"{', '.join(str(p) for p in written.values())}")
    return 0
