"""Figures (PNG for the page, PDF for a paper), one colour and marker per evaluator.

Every plotted value is a median over ok repeats with error bars from the repeats' minimum to
maximum; a case an evaluator did not finish is written at its bar's place with its mark.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from csgbench.harness.records import end_to_end_s  # noqa: E402

from .context import Context  # noqa: E402
from .identities import law_order, pass_rates  # noqa: E402
from .sheng import fit_loglog_slope, ring_cases, ring_series, table1_cases  # noqa: E402
from .style import color_of, evaluator_order, marker_of  # noqa: E402

__all__ = ["Figure", "build_figures"]


@dataclass
class Figure:
    """A written figure."""
    name: str
    title: str
    caption: str
    png: Path
    pdf: Path


def _save(fig, out_dir: Path, name: str) -> tuple[Path, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    png, pdf = out_dir / f"{name}.png", out_dir / f"{name}.pdf"
    fig.savefig(png, dpi=110, bbox_inches="tight")
    fig.savefig(pdf, bbox_inches="tight")
    plt.close(fig)
    return png, pdf


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="#777")
    ax.set_xticks([])
    ax.set_yticks([])


def _spans_decades(values) -> bool:
    vals = [v for v in values if v and v > 0]
    return bool(vals) and max(vals) / min(vals) >= 30


# ---------------------------------------------------------------------------------------

def _ring_scaling(ctx: Context, out_dir: Path) -> Figure:
    ops = sorted({str(c.param("op", "")) for c in ring_cases(ctx)}) or [""]
    fig, axes = plt.subplots(len(ops), 1, figsize=(8.0, 4.4 * len(ops)), squeeze=False)
    any_data = False
    for ax, op in zip(axes[:, 0], ops):
        plotted = False
        for col in ctx.columns:
            series = ring_series(ctx, col, op or None)
            ok = [(n, c) for n, c in series if c.ok and c.median("wall_s") is not None]
            tle = [(n, c.timeout()) for n, c in series
                   if not c.ok and c.timeout() is not None]
            if not ok and not tle:
                continue
            if ok:
                ns = np.array([n for n, _ in ok])
                med = np.array([c.median("wall_s") for _, c in ok])
                lo = med - np.array([c.minimum("wall_s") for _, c in ok])
                hi = np.array([c.maximum("wall_s") for _, c in ok]) - med
                slope = fit_loglog_slope(ns, med)
                label = col + (f" (slope {slope:.2f})" if slope is not None else "")
                ax.errorbar(ns, med, yerr=[lo, hi], color=color_of(col), marker=marker_of(col),
                            capsize=3, lw=1.5, ms=6, label=label)
                plotted = True
            if tle:
                ax.scatter([n for n, _ in tle], [t for _, t in tle], facecolors="none",
                           edgecolors=color_of(col), marker=marker_of(col), s=60,
                           label=f"{col}: over the time limit")
                plotted = True
        if plotted:
            any_data = True
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("number of spheres n")
            ax.set_ylabel("median wall time (s)")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8, bbox_to_anchor=(1.01, 1), loc="upper left")
            ax.set_title(f"ring_spheres, op={op}" if op else "ring_spheres")
        else:
            _no_data(ax, "no ring_spheres records")
    png, pdf = _save(fig, out_dir, "ring_scaling")
    return Figure("ring_scaling", "Time against the number of spheres (Sheng Table 2)",
                  "Median wall time (compute only, wall_s) of ring_spheres against n, log–log, error bars min–max over "
                  "repeats; the legend gives each evaluator's fitted log–log slope; hollow "
                  "markers: the run went over the time limit (plotted at the limit)."
                  if any_data else "No ring_spheres records in the results.", png, pdf)


def _grouped_bars(ctx: Context, out_dir: Path, name: str, key: str, ylabel: str, title: str,
                  caption: str, specs: list[str]) -> Figure:
    cols = ctx.columns
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(specs) * max(1, len(cols)) / 3 + 3), 4.6))
    if not specs or not cols:
        _no_data(ax, "no records")
        png, pdf = _save(fig, out_dir, name)
        return Figure(name, title, "No records in the results.", png, pdf)
    width = 0.8 / len(cols)
    x = np.arange(len(specs))
    all_vals = []
    for j, col in enumerate(cols):
        med, lo, hi, pos = [], [], [], []
        for i, spec in enumerate(specs):
            cell = ctx.cell(spec, col)
            m = cell.median(key)
            if m is not None:
                pos.append(x[i] + (j - (len(cols) - 1) / 2) * width)
                med.append(m)
                lo.append(m - cell.minimum(key))
                hi.append(cell.maximum(key) - m)
            elif cell.n_repeats:
                ax.text(x[i] + (j - (len(cols) - 1) / 2) * width, 0.02, cell.failure_text() or "n/a",
                        transform=ax.get_xaxis_transform(), rotation=90, ha="center",
                        va="bottom", fontsize=7, color=color_of(col), fontweight="bold")
        all_vals += med
        if med:
            ax.bar(pos, med, width, yerr=[lo, hi], color=color_of(col), capsize=2,
                   edgecolor="black", linewidth=0.4)
    if _spans_decades(all_vals):
        ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(specs, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    # Proxy handles: an evaluator with no bar (every repeat failed) keeps its colour too.
    from matplotlib.patches import Patch
    ax.legend(handles=[Patch(facecolor=color_of(c), edgecolor="black", linewidth=0.4, label=c)
                       for c in cols], fontsize=8, ncol=min(3, len(cols)))
    png, pdf = _save(fig, out_dir, name)
    return Figure(name, title, caption, png, pdf)


def _phase_breakdown(ctx: Context, out_dir: Path) -> Figure:
    ncsg_cols = ctx.ncsg_columns()
    col = ncsg_cols[0] if ncsg_cols else "ncsg"
    specs, medians, totals = [], [], []
    keys: list[str] = []
    for ref in ctx.cases:
        cell = ctx.cell(ref.spec, col)
        phases = [r["phases"] for r in cell.ok if isinstance(r.get("phases"), dict)
                  and any(isinstance(v, (int, float)) for v in r["phases"].values())]
        if not phases:
            continue
        for p in phases:
            keys += [k for k in p if k not in keys and isinstance(p[k], (int, float))]
        specs.append(ref.spec)
        medians.append({k: cell.median(lambda r, k=k: (r.get("phases") or {}).get(k)) for k in keys})
        totals.append(cell.median("wall_s"))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.7 * len(specs) + 3), 4.6))
    if not specs:
        _no_data(ax, f"no {col} phase timings")
        png, pdf = _save(fig, out_dir, "ncsg_phases")
        return Figure("ncsg_phases", f"{col} phase breakdown", "No phase timings in the results.",
                      png, pdf)
    cmap = plt.get_cmap("tab10")
    bottom = np.zeros(len(specs))
    for i, k in enumerate(keys):
        vals = np.array([m.get(k) or 0.0 for m in medians])
        sums = np.array([sum(v for v in m.values() if v) for m in medians])
        share = np.divide(100 * vals, sums, out=np.zeros_like(vals), where=sums > 0)
        ax.bar(np.arange(len(specs)), share, 0.7, bottom=bottom, color=cmap(i % 10), label=k,
               edgecolor="white", linewidth=0.5)
        bottom += share
    for i, t in enumerate(totals):
        if t is not None:
            ax.text(i, 101, f"{t:.3g} s", ha="center", va="bottom", fontsize=7)
    ax.set_ylim(0, 112)
    ax.set_xticks(np.arange(len(specs)))
    ax.set_xticklabels(specs, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("share of the summed phases (%)")
    ax.set_title(f"{col}: phases per scene")
    ax.legend(fontsize=8, bbox_to_anchor=(1.01, 1), loc="upper left")
    png, pdf = _save(fig, out_dir, "ncsg_phases")
    return Figure("ncsg_phases", f"{col} phase breakdown",
                  "Median time of each phase as a share of the phases' sum, per scene; above "
                  "each bar the median wall time of the evaluation (compute only, wall_s).", png, pdf)


def _identity_heatmap(ctx: Context, out_dir: Path) -> Figure:
    ids = ctx.data.identities
    panels = []
    for by in ("law", "family"):
        rates = pass_rates(ids, by)
        if rates:
            rows = law_order({k for k, _ in rates}) if by == "law" else sorted({k for k, _ in rates})
            panels.append((by, rows, evaluator_order({e for _, e in rates}), rates))
    if not panels:
        fig, ax = plt.subplots(figsize=(6, 3))
        _no_data(ax, "no identity records")
        png, pdf = _save(fig, out_dir, "identity_pass_rates")
        return Figure("identity_pass_rates", "Identity pass rates",
                      "No identity records in the results.", png, pdf)
    heights = [max(2.5, 0.32 * len(rows) + 1.4) for _, rows, _, _ in panels]
    width = max(6.0, 1.1 * max(len(evs) for _, _, evs, _ in panels) + 4)
    fig, axes = plt.subplots(len(panels), 1, figsize=(width, sum(heights)),
                             gridspec_kw={"height_ratios": heights}, squeeze=False,
                             layout="constrained")
    cmap = plt.get_cmap("RdYlGn").with_extremes(bad="#d9d9d9")
    for ax, (by, rows, evs, rates) in zip(axes[:, 0], panels):
        grid = np.full((len(rows), len(evs)), np.nan)
        for i, r in enumerate(rows):
            for j, e in enumerate(evs):
                rate = rates.get((r, e))
                if rate is not None and rate.rate is not None:
                    grid[i, j] = rate.rate
        im = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=1, aspect="auto")
        for i, r in enumerate(rows):
            for j, e in enumerate(evs):
                rate = rates.get((r, e))
                if rate is None:
                    text = "—"
                elif rate.rate is None:
                    text = "uns."
                else:
                    text = f"{100 * rate.rate:.0f}%\n{rate.passed}/{rate.decided}"
                ax.text(j, i, text, ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(evs)))
        ax.set_xticklabels(evs, fontsize=8)
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels(rows, fontsize=8)
        ax.set_title(f"pass rate by {by}", fontsize=10)
        fig.colorbar(im, ax=ax, fraction=0.03, pad=0.02)
    png, pdf = _save(fig, out_dir, "identity_pass_rates")
    return Figure("identity_pass_rates", "Identity pass rates",
                  "Share of identity tests passed among those evaluated; grey: all unsupported "
                  "(uns.) or not tested (—).", png, pdf)


def build_figures(ctx: Context, out_dir: Path) -> list[Figure]:
    """Write every figure into ``out_dir`` (PNG and PDF)."""
    scenes = [c.spec for c in table1_cases(ctx)]
    tri_specs = scenes + [c.spec for c in ctx.cases_named("cube_sphere_sphere") if c.spec not in scenes]
    return [
        _ring_scaling(ctx, out_dir),
        _grouped_bars(ctx, out_dir, "scene_times", end_to_end_s, "median end-to-end time (s)",
                      "Time per scene (Sheng Table 1)",
                      "Median end-to-end time (convert_s + wall_s: arrays in, arrays out) per "
                      "scene and evaluator, error bars min–max over repeats; a mark at the foot "
                      "of a bar: no ok repeat. Compute only: the tables.", scenes),
        _grouped_bars(ctx, out_dir, "scene_memory", "peak_mem_mb", "peak memory (MB)",
                      "Peak memory per scene (Sheng §7.3)",
                      "Median peak memory over the evaluation per scene and evaluator, error "
                      "bars min–max over repeats.", scenes),
        _phase_breakdown(ctx, out_dir),
        _grouped_bars(ctx, out_dir, "tris_out", "tris_out", "triangles in the result",
                      "Output triangles (Sheng Table 3)",
                      "Triangles in the result per scene and evaluator (median over ok "
                      "repeats).", tri_specs),
        _identity_heatmap(ctx, out_dir),
    ]
