"""The report's perf tables (issue #16): ratios of medians both ways, targets met or
missed, the ring slope fit, and the 1-thread figures, from synthetic records."""
from __future__ import annotations

import json
import math

import pytest

from csgbench.harness.report import build_report
from csgbench.harness.report.context import Context
from csgbench.harness.report.load import load_results
from csgbench.harness.report.perf import (RING_TARGET_N, SLOPE_TARGET, perf_tables, ring_slope,
                                 verdict_text)
from csgbench.harness.report.ratios import Ratio

from .test_report import leading_number, read_md_table


def run(spec, evaluator, wall, convert=0.0, mem=10.0, status="ok", repeat=0, threads=None,
        timeout=60.0):
    name, _, rest = spec.partition(":")
    params = dict(kv.split("=") for kv in rest.split(",")) if rest else {}
    params = {k: (int(v) if v.isdigit() else v) for k, v in params.items()}
    rec = {"kind": "run", "case": name, "case_spec": spec, "params": params,
           "evaluator": evaluator, "repeat": repeat, "status": status, "timeout_s": timeout,
           "threads": threads}
    if status == "ok":
        rec.update(wall_s=wall, convert_s=convert, peak_mem_mb=mem, tris_out=100)
    else:
        rec.update(wall_s=None, error="over the time limit")
    return rec


def repeats(spec, evaluator, walls, **kw):
    return [run(spec, evaluator, w, repeat=i, **kw) for i, w in enumerate(walls)]


def tables(tmp_path, recs):
    path = tmp_path / "perf.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    ctx = Context.from_data(load_results([path]))
    scenes, targets, _ = perf_tables(ctx)
    return ctx, {r[0]: dict(zip(scenes.columns, r)) for r in scenes.rows}, \
        {r[0]: dict(zip(targets.columns, r)) for r in targets.rows}


def target_row(targets, start):
    (row,) = [v for k, v in targets.items() if k.startswith(start)]
    return row


def test_ratios_are_of_medians_end_to_end_and_compute_only(tmp_path):
    recs = (repeats("gear", "ncsg", [1, 2, 3, 4, 50], convert=1.0)
            + repeats("gear", "manifold3d", [5, 6, 6, 6, 7], convert=0.0))
    _, scenes, _ = tables(tmp_path, recs)
    row = scenes["gear"]
    assert math.isclose(leading_number(row["ncsg / manifold3d compute"]), 3 / 6, rel_tol=1e-3)
    assert math.isclose(leading_number(row["ncsg / manifold3d end to end"]), 4 / 6, rel_tol=1e-3)
    assert row["Time target"] == "met"


def test_a_scene_over_manifold3d_either_way_misses(tmp_path):
    # compute only under manifold3d, end to end over it: the conversion counts
    recs = (repeats("gear", "ncsg", [0.5] * 5, convert=1.0)
            + repeats("gear", "manifold3d", [1.0] * 5))
    _, scenes, targets = tables(tmp_path, recs)
    assert scenes["gear"]["Time target"] == "missed"
    assert target_row(targets, "ncsg / manifold3d ≤ 1 on every scene (end to end)")[
        "Verdict"].startswith("missed (0 met, 1 missed")
    assert target_row(targets, "ncsg / manifold3d ≤ 1 on every scene (compute only)")[
        "Verdict"].startswith("met (1 met")


def test_ring_800_has_the_stricter_target(tmp_path):
    spec = f"ring_spheres:n={RING_TARGET_N}"
    recs = repeats(spec, "ncsg", [0.7] * 5) + repeats(spec, "manifold3d", [1.0] * 5)
    _, scenes, targets = tables(tmp_path, recs)
    assert scenes[spec]["Target"] == "≤ 0.5" and scenes[spec]["Time target"] == "missed"
    row = target_row(targets, "ncsg / manifold3d ≤ 0.5 on ring n=800 (end to end)")
    assert row["Verdict"].startswith("missed") and "0.7" in row["Measured"]


def test_a_tle_of_ncsg_is_a_lower_bound_that_misses(tmp_path):
    recs = ([run("menger:level=2", "ncsg", None, status="tle", timeout=60.0)]
            + repeats("menger:level=2", "manifold3d", [2.0] * 5))
    _, scenes, _ = tables(tmp_path, recs)
    row = scenes["menger:level=2"]
    assert row["ncsg / manifold3d end to end"].startswith("> 30")
    assert row["Time target"] == "missed" and row["ncsg end to end (s)"] == "TLE"


def test_a_failed_target_side_gives_no_ratio_and_no_verdict(tmp_path):
    recs = (repeats("gear", "ncsg", [1.0] * 5)
            + [run("gear", "manifold3d", None, status="tle")])
    _, scenes, targets = tables(tmp_path, recs)
    assert scenes["gear"]["Time target"] == "n/a"
    assert "not decided" in target_row(targets, "ncsg / manifold3d ≤ 1 on every scene (end")[
        "Verdict"]


def test_memory_is_compared_with_manifold3ds(tmp_path):
    recs = (repeats("gear", "ncsg", [1.0] * 5, mem=50.0)
            + repeats("gear", "manifold3d", [2.0] * 5, mem=40.0)
            + repeats("menger:level=1", "ncsg", [1.0] * 5, mem=30.0)
            + repeats("menger:level=1", "manifold3d", [2.0] * 5, mem=40.0))
    _, scenes, targets = tables(tmp_path, recs)
    assert scenes["gear"]["Memory ≤ manifold3d"] == "missed"
    assert scenes["menger:level=1"]["Memory ≤ manifold3d"] == "met"
    row = target_row(targets, "ncsg peak memory")
    assert row["Verdict"].startswith("missed (1 met, 1 missed") and "gear" in row["Measured"]


def test_one_thread_figures_are_the_ratio_of_ncsg_1t_to_ncsg(tmp_path):
    recs = (repeats("gear", "ncsg", [1.0] * 5, threads=2)
            + repeats("gear", "ncsg-1t", [1.6] * 5, threads=1)
            + repeats("gear", "manifold3d", [2.0] * 5))
    _, scenes, _ = tables(tmp_path, recs)
    row = scenes["gear"]
    assert row["ncsg threads"] == "2"
    assert math.isclose(leading_number(row["1 thread / all threads"]), 1.6, rel_tol=1e-3)


def ring_records(exponent, evaluator, skip_tle_at=None):
    recs = []
    for n in range(100, 801, 100):
        spec = f"ring_spheres:n={n}"
        if n == skip_tle_at:
            recs.append(run(spec, evaluator, None, status="tle"))
        else:
            recs += repeats(spec, evaluator, [1e-3 * n ** exponent] * 5)
    return recs


@pytest.mark.parametrize("exponent", [1.0, 1.35])
def test_the_ring_slope_is_the_log_log_fit_over_n_100_to_800(tmp_path, exponent):
    recs = ring_records(exponent, "ncsg") + ring_records(1.1, "manifold3d")
    ctx, _, targets = tables(tmp_path, recs)
    slope, ns = ring_slope(ctx, "ncsg", "wall_s")
    assert math.isclose(slope, exponent, rel_tol=1e-6) and ns == list(range(100, 801, 100))
    row = target_row(targets, f"ncsg slope ≤ {SLOPE_TARGET:g} over ring n=100…800 (compute")
    assert row["Verdict"] == ("met" if exponent <= SLOPE_TARGET else "missed")
    assert "manifold3d 1.1" in row["Measured"]


def test_a_tle_point_is_left_out_of_the_slope_and_said(tmp_path):
    recs = ring_records(1.0, "ncsg", skip_tle_at=800) + ring_records(1.0, "manifold3d")
    ctx, _, targets = tables(tmp_path, recs)
    slope, ns = ring_slope(ctx, "ncsg", "wall_s")
    assert 800 not in ns and math.isclose(slope, 1.0, rel_tol=1e-6)
    row = target_row(targets, f"ncsg slope ≤ {SLOPE_TARGET:g} over ring n=100…800 (end")
    assert row["Verdict"] == "met on 7 of 8 points"


@pytest.mark.parametrize("ratio,limit,expected", [
    (Ratio("0.9×", 0.9), 1.0, "met"), (Ratio("1.1×", 1.1), 1.0, "missed"),
    (Ratio("> 2×", 2.0, True), 1.0, "missed"), (Ratio("> 0.5×", 0.5, True), 1.0, "n/a"),
    (Ratio("n/a (x)"), 1.0, "n/a")])
def test_verdicts(ratio, limit, expected):
    assert verdict_text(ratio, limit) == expected


def test_the_page_has_the_perf_section(tmp_path):
    recs = repeats("gear", "ncsg", [1.0] * 5) + repeats("gear", "manifold3d", [2.0] * 5)
    src = tmp_path / "perf.jsonl"
    src.write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    build_report([src], tmp_path / "out")
    page = (tmp_path / "out" / "index.html").read_text(encoding="utf-8")
    assert "Performance vs manifold3d" in page
    _, rows = read_md_table(tmp_path / "out" / "tables" / "perf_targets.md")
    assert rows and rows[0]["Verdict"].startswith("met")


def test_quickcsg_one_core_times_are_the_target_on_t1_and_sprocket(tmp_path):
    t1 = "csg:file=thingicsg/QuickCSG/T1/T1.csg"
    sprocket = "csg:file=thingicsg/QuickCSG/Sprocket/sprocket.csg"
    recs = (repeats(t1, "ncsg", [0.2] * 5) + repeats(t1, "manifold3d", [0.5] * 5)
            + repeats(sprocket, "ncsg", [0.1] * 5) + repeats(sprocket, "manifold3d", [0.2] * 5))
    _, _, targets = tables(tmp_path, recs)
    row = target_row(targets, "ncsg below QuickCSG's published time on T1 (0.297 s")
    assert row["Verdict"] == "met"
    row = target_row(targets, "ncsg below QuickCSG's published time on Sprocket (0.069 s")
    assert row["Verdict"] == "missed"


def phased(spec, phases_per_repeat, counters=None):
    """ncsg repeats carrying phase timings (and counters)."""
    recs = repeats(spec, "ncsg", [sum(p.values()) for p in phases_per_repeat])
    for rec, phases in zip(recs, phases_per_repeat):
        rec.update(phases=phases, counters=dict(counters or {}))
    return recs


def phase_rows(tmp_path, recs):
    path = tmp_path / "perf.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    _, _, table = perf_tables(Context.from_data(load_results([path])))
    return {r[0]: dict(zip(table.columns, r)) for r in table.rows}


def test_phase_shares_are_medians_over_the_summed_phases(tmp_path):
    recs = phased("gear", [{"validate": 1.0, "intersection": 3.0, "output": 0.0},
                           {"validate": 1.0, "intersection": 3.0, "output": 1.0},
                           {"validate": 9.0, "intersection": 3.0, "output": 0.0}])
    row = phase_rows(tmp_path, recs)["gear"]
    # medians 1, 3, 0 (a phase a record lacks counts 0): shares of their sum, 4
    assert row["validate (%)"] == "25" and row["intersection (%)"] == "75"
    assert row["output (%)"] == "0" and row["general (%)"] == "0"
    assert row["General path"] == "no" and row["Largest sub-phase"] == "–"


def test_the_largest_sub_phase_and_the_general_path_are_named(tmp_path):
    counters = {"general_path": 1, "general_us_classify": 3_000_000, "general_us_points": 500_000,
                "validate_us_bvh": 1_000_000, "output_triangles": 10**9}
    recs = phased("menger", [{"validate": 2.0, "general": 8.0}] * 3, counters)
    row = phase_rows(tmp_path, recs)["menger"]
    assert row["general (%)"] == "80"
    assert row["General path"] == "yes"
    assert row["Largest sub-phase"] == "general_us_classify 30 %"


def test_scenes_without_phase_timings_have_no_phase_row(tmp_path):
    recs = repeats("gear", "ncsg", [1.0] * 3) + repeats("gear", "manifold3d", [2.0] * 3)
    assert phase_rows(tmp_path, recs) == {}
