"""The ``openscad`` command line: flattening a ``.scad`` program to CSG, and rendering a CSG
subtree our front end does not read itself (``hull``, ``linear_extrude``...) to a mesh.

Both are cached under ``results/openscad-cache/`` (or ``$CSGBENCH_OPENSCAD_CACHE``) by a hash
of what they depend on (the text, the files it reads, the openscad version), because every
worker process of a sweep builds its case again. The output path given to ``openscad`` is
always absolute: a relative ``-o`` is taken relative to the input's folder, which may be
read-only.
"""
from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from csgbench.harness.atomic import atomic_write, file_lock

__all__ = ["OpenscadMissing", "OpenscadError", "NotSolid", "openscad_binary", "openscad_version",
           "cache_dir", "flatten_scad", "render_csg_text", "run_openscad"]

#: seconds one openscad call may take before it is given up (a minkowski can be slow)
DEFAULT_TIMEOUT_S = float(os.environ.get("CSGBENCH_OPENSCAD_TIMEOUT", "900"))


class OpenscadMissing(RuntimeError):
    """The ``openscad`` program is not installed (or not on PATH)."""


class OpenscadError(ValueError):
    """``openscad`` rejected its input; the message is OpenSCAD's own (``output``: all it
    printed)."""

    def __init__(self, message: str, output: str = "") -> None:
        super().__init__(message)
        self.output = output or message


class NotSolid(OpenscadError):
    """The rendered object is 2-D (OpenSCAD ignores a 2-D object among 3-D ones)."""


def openscad_binary() -> str:
    """The path of ``openscad`` (``$CSGBENCH_OPENSCAD`` or PATH)."""
    exe = os.environ.get("CSGBENCH_OPENSCAD") or shutil.which("openscad")
    if not exe or not Path(exe).is_file():
        raise OpenscadMissing("the openscad program is not installed (Debian package "
                              "openscad; `make setup` installs it)")
    return exe


@functools.lru_cache(maxsize=None)
def openscad_version() -> str:
    """``"OpenSCAD version 2021.01"``, as the program prints it."""
    out = subprocess.run([openscad_binary(), "--version"], capture_output=True, text=True,
                         timeout=60)
    return (out.stdout + out.stderr).strip().splitlines()[-1] if (out.stdout + out.stderr).strip() \
        else "unknown"


def cache_dir() -> Path:
    env = os.environ.get("CSGBENCH_OPENSCAD_CACHE")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "results" / "openscad-cache"


def _messages(text: str) -> str:
    """OpenSCAD's errors (and, when there are none, its warnings) in one line."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("ERROR") or "error" in ln.lower()]
    pick = errors or [ln for ln in lines if ln.startswith("WARNING")] or lines[-3:]
    return " | ".join(pick)[:2000]


def run_openscad(args: list[str], output: Path, timeout_s: float | None = DEFAULT_TIMEOUT_S,
                 cwd: str | None = None) -> subprocess.CompletedProcess:
    """``openscad -o OUTPUT ARGS...`` with an absolute output path (``timeout_s=None``: no
    limit of its own, for a caller whose worker enforces one).

    Raises
    ------
    OpenscadError
        openscad exited with an error or wrote nothing; the message is its own output.
    """
    output = Path(output).resolve()
    cmd = [openscad_binary(), "-o", str(output)] + args
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired as exc:
        raise OpenscadError(f"openscad took longer than {exc.timeout:g} s") from exc
    if done.returncode != 0 or not output.is_file():
        said = done.stderr + done.stdout
        raise OpenscadError(_messages(said) or f"openscad exited with status {done.returncode}",
                            said)
    return done


def _digest(*parts: str | bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p if isinstance(p, bytes) else p.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()[:24]


def _file_stamp(path: Path) -> str:
    st = path.stat()
    return f"{path.resolve()}:{st.st_size}:{st.st_mtime_ns}"


def flatten_scad(path: str | os.PathLike) -> tuple[str, str]:
    """The flattened CSG text of a ``.scad`` program (``openscad -o x.csg``), cached.

    Returns ``(csg_text, openscad_log)``. Raises :class:`OpenscadError` (with OpenSCAD's
    message) when openscad rejects the program, :class:`OpenscadMissing` without openscad.
    """
    path = Path(path).resolve()
    key = _digest("flatten", openscad_version(), str(path), path.read_bytes())
    out = cache_dir() / "flat" / f"{key}.csg"
    log = out.with_suffix(".log")
    with file_lock(out):
        if not out.is_file():
            def write(tmp: Path) -> None:
                done = run_openscad([str(path)], tmp, cwd=str(path.parent))
                log.write_text(done.stderr, encoding="utf-8")
            atomic_write(out, write)
    return out.read_text(encoding="utf-8"), (log.read_text(encoding="utf-8")
                                              if log.is_file() else "")


_EMPTY = re.compile(r"top level object is empty", re.IGNORECASE)
_NOT_3D = re.compile(r"not a 3D object", re.IGNORECASE)


def render_csg_text(text: str, depends_on: list[Path] = ()) -> tuple[np.ndarray, np.ndarray] | None:
    """The mesh openscad renders for a CSG text (its own CGAL engine), cached.

    ``depends_on`` are the files the text reads (imports), part of the cache key. Returns
    ``None`` when the object is empty; raises :class:`NotSolid` when it is 2-D (not cached:
    openscad says so in a tenth of a second). Vertices come through binary STL (float32): OpenSCAD's
    text exports keep only 6 significant digits.
    """
    from csgbench.cases.models import read_mesh_file
    key = _digest("render", openscad_version(), text, *[_file_stamp(p) for p in depends_on])
    d = cache_dir() / "render"
    mesh = d / f"{key}.npz"
    with file_lock(mesh):
        if not mesh.is_file():
            d.mkdir(parents=True, exist_ok=True)
            src = d / f"{key}.csg"
            src.write_text(text, encoding="utf-8")
            stl = d / f".{key}.{os.getpid()}.stl"
            try:
                run_openscad(["--export-format", "binstl", str(src)], stl)
                V, F = read_mesh_file(stl)
            except OpenscadError as exc:
                if _NOT_3D.search(exc.output):
                    raise NotSolid("the object is 2-D", exc.output) from exc
                if not _EMPTY.search(exc.output):
                    raise
                V, F = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
            finally:
                stl.unlink(missing_ok=True)
            atomic_write(mesh, lambda tmp: np.savez(tmp, V=V, F=F))
    with np.load(mesh) as z:
        V, F = z["V"], z["F"]
    return None if len(F) == 0 else (V, F)
