"""The environment columns of every record: machine, library versions, commit."""
from __future__ import annotations

import functools
import os
import platform
import socket
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["machine_info", "library_versions", "git_commit", "environment", "REPO_ROOT"]

REPO_ROOT = Path(__file__).resolve().parent.parent
_LIBS = ("numpy", "manifold3d", "libigl", "pymeshlab", "trimesh", "pandas", "csgbench")


@functools.lru_cache(maxsize=1)
def machine_info() -> dict:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        mem_gb = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError):
        mem_gb = None
    return {
        "host": socket.gethostname(),
        "cpu": cpu,
        "n_cpus": os.cpu_count(),
        "mem_gb": round(mem_gb, 1) if mem_gb else None,
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
    }


@functools.lru_cache(maxsize=1)
def library_versions() -> dict:
    out = {}
    for name in _LIBS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    try:  # CGAL is a C++ header library: ask our module what it was built against
        from csgbench.baselines import _cgal  # type: ignore[attr-defined]
        out["cgal"] = _cgal.cgal_version()
    except Exception:
        out["cgal"] = None
    return out


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    try:
        sha = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10).stdout.strip()
        return (sha + ("-dirty" if dirty else "")) if sha else None
    except (OSError, subprocess.SubprocessError):
        return None


def environment() -> dict:
    """The environment columns of this process's records: ``machine``, ``host``, ``libs``,
    ``git_commit``."""
    m = machine_info()
    return {"machine": m, "host": m["host"], "libs": library_versions(),
            "git_commit": git_commit()}
