"""The "Real scenes" table: CSG written by others (OpenSCAD programs, QuickCSG's benchmark
scenes; the ``csg:`` and ``scad:`` cases), each evaluator's status, time and output
triangles, beside QuickCSG's published times of the same scenes."""
from __future__ import annotations

from pathlib import PurePosixPath

from .aggregate import NOT_MEASURED, WRONG_MARK, format_count, format_number
from .common import MARK_LEGEND, hardware_note, ours_hardware_note
from .context import CaseRef, Context
from .published import PAPERS, published_table
from .table import Table

__all__ = ["real_scene_cases", "scene_label", "quickcsg_scene_of", "quickcsg_published_times",
           "real_scene_tables"]

_KINDS = ("csg", "scad")
# thingiCSG file (under QuickCSG/) -> the scene's name in the QuickCSG paper's tables
_QUICKCSG_SCENES = {
    "T1/T1.csg": "T1 (thingiCSG T1)",
    "Sprocket/sprocket.csg": "Sprocket",
    "knots42/H.csg": "H (thingiCSG knots42)",
    "Organic/organic.csg": "Organic",
}


def real_scene_cases(ctx: Context) -> list[CaseRef]:
    return sorted(ctx.cases_named(*_KINDS), key=lambda r: scene_label(r))


def _file(ref: CaseRef) -> str:
    return str(ref.param("file", ref.spec.partition("=")[2]))


def scene_label(ref: CaseRef) -> str:
    """``QuickCSG/Sprocket/sprocket.csg`` for a file of the thingiCSG folder (named
    ``thingicsg/...`` or by a path through it), else the file's name."""
    f = _file(ref)
    if f.startswith("thingicsg/"):
        return f[len("thingicsg/"):]
    if "/thingicsg/" in f:
        return f.rsplit("/thingicsg/", 1)[1]
    return PurePosixPath(f).name or f


def quickcsg_scene_of(ref: CaseRef) -> str | None:
    """The QuickCSG paper's name of the scene a case is, or None."""
    label = scene_label(ref)
    for path, name in _QUICKCSG_SCENES.items():
        if label.endswith(path):
            return name
    return None


def _cell(ctx: Context, spec: str, column: str) -> str:
    """``0.345 s, 7864 tris`` for ok repeats; the marks of the others."""
    cell = ctx.cell(spec, column)
    if cell.n_repeats == 0 or not cell.ok:
        return cell.text("wall_s")
    text = f"{format_number(cell.median('wall_s'))} s, {format_count(cell.median('tris_out'))} tris"
    if cell.wrong:
        text += WRONG_MARK
    if len(cell.ok) < cell.n_repeats:
        text += f" ({cell.failure_text()})"
    return text


def _count(value) -> str:
    return format_count(value) if isinstance(value, (int, float)) else NOT_MEASURED


def _skip_reason(ctx: Context, spec: str) -> str:
    """Why a scene has no run at all (the case was skipped or refused for every evaluator)."""
    reasons: list[str] = []
    for col in ctx.columns:
        cell = ctx.cell(spec, col)
        if not cell.n_repeats:
            continue
        if not all(r.get("status") in ("skipped", "invalid_input") for r in cell.records):
            return ""
        reasons += [x for x in cell.reasons if x not in reasons]
    return "; ".join(reasons)


def quickcsg_published_times(scene: str) -> list[tuple[float, str]]:
    """QuickCSG's own published times of a scene: ``(seconds, method as printed)``."""
    rows = published_table("quickcsg2017")
    rows = rows[(rows["scene"] == scene) & rows["method"].str.startswith("QuickCSG")]
    out = []
    for _, r in rows.iterrows():
        try:
            out.append((float(r["seconds"]), str(r["method"])))
        except (TypeError, ValueError):    # a range or a partial result, as printed
            continue
    return out


def _published_times(scene: str | None) -> str:
    if scene is None:
        return ""
    return "; ".join(f"{s:g} ({m})" for s, m in quickcsg_published_times(scene))


def _ours(ctx: Context) -> Table:
    rows = []
    for ref in real_scene_cases(ctx):
        rendered = ref.param("rendered_leaves")
        rows.append([scene_label(ref), ref.case,
                     _count(ctx.case_fact(ref.spec, "n_primitives")),
                     _count(ctx.case_fact(ref.spec, "faces_total")),
                     _count(rendered) if rendered is not None else NOT_MEASURED]
                    + [_cell(ctx, ref.spec, col) for col in ctx.columns]
                    + [_published_times(quickcsg_scene_of(ref)), _skip_reason(ctx, ref.spec)])
    return Table(
        name="real_scenes", title="Real scenes — CSG written by others: median time, output triangles",
        columns=["Scene", "Kind", "Primitives", "Input triangles", "Rendered leaves"]
        + list(ctx.columns) + ["QuickCSG published (s)", "Not run because"],
        rows=rows,
        caption=(f"{ours_hardware_note(ctx)} Scenes of the thingiCSG collection and the user's "
                 "own .csg/.scad files. Rendered leaves: nodes our front end does not read "
                 "(hull, linear_extrude, ...) rendered by the openscad program into one mesh "
                 f"each. QuickCSG's published times are from {PAPERS['quickcsg2017'].citation} "
                 f"(their hardware: {PAPERS['quickcsg2017'].hardware}): compare ratios, not "
                 "absolute times."),
        notes=[MARK_LEGEND], empty_note="no csg: or scad: records in the results")


def _published(ctx: Context) -> Table:
    frame = published_table("quickcsg2017")
    scenes = set(_QUICKCSG_SCENES.values())
    rows = [[r["scene"], r["table"], r["method"], r["seconds"], r["input_triangles"],
             r["hardware"]] for _, r in frame.iterrows() if r["scene"] in scenes]
    return Table(
        name="real_scenes_published", title="QuickCSG's published times of these scenes",
        columns=["Scene", "Table", "System", "Seconds", "Input facets", "Hardware"],
        rows=rows, caption=hardware_note("quickcsg2017"), published=True)


def real_scene_tables(ctx: Context) -> list[Table]:
    return [_ours(ctx), _published(ctx)]
