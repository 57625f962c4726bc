"""Off-screen pictures of the result meshes (matplotlib, Agg), one per case and evaluator.

Faces are Lambert-shaded from a light near the eye; faces turned away from the eye are drawn
red, so an inside-out or open result shows at a glance. Huge meshes are subsampled for
drawing only.
"""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from .context import Context  # noqa: E402

__all__ = ["Thumbnail", "load_mesh", "render_mesh", "build_thumbnails", "MAX_DRAWN_FACES"]

MAX_DRAWN_FACES = 15000
_ELEV, _AZIM = 22.0, -58.0
_FRONT = np.array([0.62, 0.72, 0.86])        # bounded result
_FRONT_UNBOUNDED = np.array([0.75, 0.65, 0.88])  # unbounded result (its complement's boundary)
_BACK = np.array([0.85, 0.25, 0.2])


@dataclass
class Thumbnail:
    """The picture of one evaluator's result on one case (``png`` None: see ``note``)."""
    spec: str
    column: str
    png: Path | None
    note: str = ""
    status: str = ""


def load_mesh(path: Path) -> tuple[np.ndarray, np.ndarray, bool]:
    """Vertices, triangles and the unbounded flag of a result mesh file.

    ``.npz`` files hold arrays ``V``, ``F`` and optionally ``unbounded``; any other format is
    read with trimesh (``.ply``, ``.obj``, ``.off``, ``.stl``...).
    """
    path = Path(path)
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as z:
            V = np.asarray(z["V"], dtype=float).reshape(-1, 3)
            F = np.asarray(z["F"], dtype=np.int64).reshape(-1, 3)
            unbounded = bool(z["unbounded"]) if "unbounded" in z.files else False
        return V, F, unbounded
    import trimesh
    mesh = trimesh.load(path, force="mesh", process=False)
    return (np.asarray(mesh.vertices, dtype=float).reshape(-1, 3),
            np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3), False)


def _eye() -> np.ndarray:
    e, a = np.radians(_ELEV), np.radians(_AZIM)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def render_mesh(V: np.ndarray, F: np.ndarray, unbounded: bool, out_png: Path, title: str = "",
                size_px: int = 200) -> str:
    """Draw a mesh into a PNG; returns a note (subsampling, empty mesh)."""
    note = ""
    dpi = 100
    fig = plt.figure(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    ax = fig.add_axes([0, 0, 1, 0.9], projection="3d")
    ax.set_axis_off()
    if len(F) == 0:
        ax.text2D(0.5, 0.5, "all space" if unbounded else "empty result", ha="center",
                  va="center", transform=ax.transAxes, color="#555")
        note = "empty mesh"
    else:
        if len(F) > MAX_DRAWN_FACES:
            # Draw a sample of the faces that face the eye: on a correct closed surface the
            # others are hidden anyway, and sampled-out front faces would otherwise let the
            # back faces show through in red as if the result were inside-out.
            t = V[F]
            n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) * (-1.0 if unbounded else 1.0)
            front = np.flatnonzero(n @ _eye() >= 0)
            pool = front if len(front) else np.arange(len(F))
            rng = np.random.default_rng(0)
            if len(pool) > MAX_DRAWN_FACES:
                pool = np.sort(rng.choice(pool, MAX_DRAWN_FACES, replace=False))
            F = F[pool]
            note = f"drawn: {len(F)} of the {len(t)} faces (front-facing)"
        tri = V[F]
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        lengths = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
        if unbounded:
            normals = -normals
        eye = _eye()
        light = eye + np.array([0.3, -0.2, 0.5])
        light /= np.linalg.norm(light)
        facing = normals @ eye
        lambert = np.abs(normals @ light)
        base = np.where((facing >= 0)[:, None], _FRONT_UNBOUNDED if unbounded else _FRONT, _BACK)
        colors = np.clip(base * (0.25 + 0.75 * lambert[:, None]), 0, 1)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=colors, edgecolors="none",
                                             linewidths=0))
        lo, hi = V[np.unique(F)].min(axis=0), V[np.unique(F)].max(axis=0)
        span = np.maximum(hi - lo, 1e-9 * max(1.0, float(np.max(hi - lo))))
        ax.set_xlim(lo[0], lo[0] + span[0])
        ax.set_ylim(lo[1], lo[1] + span[1])
        ax.set_zlim(lo[2], lo[2] + span[2])
        ax.set_box_aspect(tuple(np.maximum(span / span.max(), 0.05)))
        ax.view_init(elev=_ELEV, azim=_AZIM)
    fig.text(0.5, 0.98, title, ha="center", va="top", fontsize=8)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=dpi)
    plt.close(fig)
    return note


def _file_name(spec: str, column: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", f"{spec}__{column}").strip("_")[:80]
    digest = hashlib.sha1(f"{spec}\0{column}".encode()).hexdigest()[:8]
    return f"{stem}_{digest}.png"


def _mesh_record(records: list[dict]) -> dict | None:
    """The record whose mesh is drawn: an ok repeat's first, else any repeat's that kept one."""
    ranked = sorted(records, key=lambda r: (r.get("status") != "ok", r.get("repeat") or 0))
    for r in ranked:
        if r.get("mesh_path"):
            return r
    return None


def build_thumbnails(ctx: Context, out_dir: Path) -> list[Thumbnail]:
    """One thumbnail (or a note saying why there is none) per case and evaluator that ran."""
    thumbs = []
    for ref, col, cell in ctx.run_cells():
        status = "ok" if len(cell.ok) == cell.n_repeats else cell.failure_text()
        rec = _mesh_record(cell.records)
        if rec is None:
            thumbs.append(Thumbnail(ref.spec, col, None, "no mesh kept", status))
            continue
        path = Path(rec.get("results_dir") or ".") / str(rec["mesh_path"])
        if not path.exists():
            thumbs.append(Thumbnail(ref.spec, col, None, f"mesh missing: {rec['mesh_path']}",
                                    status))
            continue
        try:
            V, F, unbounded = load_mesh(path)
            if len(F) and (F.min() < 0 or F.max() >= len(V)):
                raise ValueError("face index out of range")
            png = out_dir / _file_name(ref.spec, col)
            title = f"{col} — {len(F)} tris" + (" (unbounded)" if unbounded else "")
            if rec.get("status") != "ok":
                title += f" [{rec.get('status')}]"
            note = render_mesh(V, F, unbounded, png, title)
            thumbs.append(Thumbnail(ref.spec, col, png, note, status))
        except Exception as exc:  # an unreadable file is noted, never fatal
            thumbs.append(Thumbnail(ref.spec, col, None,
                                    f"unreadable mesh {rec['mesh_path']}: {exc}", status))
    return thumbs
