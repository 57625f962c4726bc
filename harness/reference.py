"""The reference result of a case: the output of the first exact baseline that succeeds.

Candidates: cgal-nef, cgal-corefine, libigl (all exact inside; their output vertices are
rounded to doubles once); the sweep tries them fastest for the input first (corefinement for
closed manifolds, Nef where complements need it, :meth:`csgbench.harness.runner._Sweep.reference_order`). The reference mesh and which evaluator produced it are cached
next to the results file, so a resumed or repeated sweep does not pay for it again.
"""
from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

__all__ = ["REFERENCE_ORDER", "case_slug", "ReferenceStore"]

REFERENCE_ORDER = ("cgal-nef", "cgal-corefine", "libigl")


def case_slug(case_spec: str) -> str:
    """A file-name-safe, unique name for a case spec."""
    readable = re.sub(r"[^A-Za-z0-9_.=-]+", "_", case_spec)[:60]
    digest = hashlib.sha1(case_spec.encode()).hexdigest()[:8]
    return f"{readable}-{digest}"


class ReferenceStore:
    """Reference meshes of cases, kept in ``<dir>/<slug>.npz`` with ``<slug>.json`` beside."""

    def __init__(self, directory: str | Path) -> None:
        self.dir = Path(directory)

    def mesh_path(self, case_spec: str) -> Path:
        return self.dir / f"{case_slug(case_spec)}.npz"

    def meta_path(self, case_spec: str) -> Path:
        return self.dir / f"{case_slug(case_spec)}.json"

    def get(self, case_spec: str) -> dict | None:
        """``{"evaluator": name | None, "mesh": path | None, "tried": {...}}`` or None if not yet decided."""
        p = self.meta_path(case_spec)
        if not p.exists():
            return None
        meta = json.loads(p.read_text())
        if meta.get("evaluator") and not self.mesh_path(case_spec).exists():
            return None
        return meta

    def put(self, case_spec: str, evaluator: str | None, tried: dict, **extra) -> dict:
        """Record the reference of ``case_spec`` (``extra``: e.g. the inputs' hash it is of)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        meta = {"case_spec": case_spec, "evaluator": evaluator, "tried": tried,
                "mesh": str(self.mesh_path(case_spec)) if evaluator else None, **extra}
        self.meta_path(case_spec).write_text(json.dumps(meta, indent=1))
        return meta
