"""The report: built from a results file, every number checked against the records directly.

The expected values here are computed from the JSON lines with the standard library and
numpy, not with the report's own code, so a wrong median or a hidden failure shows.
"""
from __future__ import annotations

import base64
import json
import math
import re
import shutil
import subprocess
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from csgbench.harness.report import build_report

DATA = Path(__file__).with_name("data")
SAMPLE = DATA / "sample_results.jsonl"
# A really recorded run (csgbench run on three small cases with every evaluator, a hanging
# and a crashing one, and a small identity sweep); the sample above is hand-made to exercise
# every mark.
RECORDED = [DATA / "recorded" / "recorded_results.jsonl", DATA / "recorded" / "identities.jsonl"]
SOURCES = {"sample": [SAMPLE], "recorded": RECORDED}

TABLES = [
    "sheng_table1", "sheng_table1_published", "sheng_table1_ratios",
    "sheng_table2", "sheng_table2_published", "sheng_table2_ratios", "sheng_table2_slopes",
    "sheng_table3", "sheng_table3_published", "sheng_table3_ratios",
    "sheng_memory", "sheng_memory_published",
    "barki_table1", "barki_table1_published", "barki_table1_ratios",
    "barki_table2", "barki_table2_exact", "barki_table2_published", "barki_table2_ratios",
    "barki_table4", "barki_table4_published",
    "barki_table5", "barki_table5_published", "barki_table5_comparison",
    "real_scenes", "real_scenes_published",
    "identity_laws", "identity_families", "summary",
]
FIGURES = ["ring_scaling", "scene_times", "scene_memory", "ncsg_phases", "tris_out",
           "identity_pass_rates"]
MARKS = {"tle": "TLE", "mle": "MLE", "fail": "Fail", "unsupported": "unsupported",
         "invalid_input": "invalid input", "unavailable": "unavailable", "skipped": "skipped"}
COMMAND = "csgbench report tests/data/sample_results.jsonl --out reports/"


# ---------------------------------------------------------------------------------------
# Independent readings of the records and of the written Markdown tables

def read_jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def run_groups(records: list[dict]) -> dict[tuple[str, str], list[dict]]:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in records:
        if r.get("kind", "run") == "run":
            groups[(r["case_spec"], r["evaluator"])].append(r)
    return groups


def ok_median(recs: list[dict], get) -> float | None:
    vals = [get(r) for r in recs if r["status"] == "ok"]
    vals = [float(v) for v in vals if v is not None]
    return float(np.median(vals)) if vals else None


def read_md_table(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.startswith("|")]
    split = lambda ln: [c.strip() for c in ln.strip()[1:-1].split(" | ")]  # noqa: E731
    header = split(lines[0])
    rows = [dict(zip(header, split(ln))) for ln in lines[2:]]
    return header, rows


def leading_number(text: str) -> float:
    m = re.match(r"^[-+]?(\d+\.?\d*|\.\d+)(e[-+]?\d+)?", text)
    assert m, f"no number at the start of {text!r}"
    return float(m.group(0))


def assert_cell(text: str, recs: list[dict], get, what: str) -> None:
    """A table cell agrees with the repeats: the median of the ok ones, the marks of the others."""
    statuses = [r["status"] for r in recs]
    expected = ok_median(recs, get)
    if all(s != "ok" for s in statuses):
        for s in set(statuses):
            assert MARKS[s] in text, f"{what}: mark {MARKS[s]} missing in {text!r}"
        return
    if expected is None:
        assert text.startswith("n/a"), f"{what}: {text!r} for a value no record holds"
        return
    got = leading_number(text)
    assert math.isclose(got, expected, rel_tol=6e-3, abs_tol=1e-12), \
        f"{what}: table {got}, records {expected}"
    for s in set(statuses) - {"ok"}:
        k = statuses.count(s)
        assert f"{MARKS[s]} {k}/{len(statuses)}" in text, f"{what}: {text!r} hides {s}"


# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module", params=list(SOURCES))
def source(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def records(source) -> list[dict]:
    return [r for p in SOURCES[source] for r in read_jsonl(p)]


@pytest.fixture(scope="module")
def report(tmp_path_factory, source):
    out = tmp_path_factory.mktemp(f"report-{source}")
    written = build_report(SOURCES[source], out, commands=[COMMAND])
    return out, written


def test_every_expected_file_is_written(report):
    out, written = report
    for name in TABLES:
        for ext in ("md", "tex", "html"):
            path = out / "tables" / f"{name}.{ext}"
            assert path.is_file() and path.stat().st_size > 0, path
            assert written[f"tables/{name}.{ext}"] == path
    for name in FIGURES:
        for ext in ("png", "pdf"):
            path = out / "figures" / f"{name}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path
    assert (out / "index.html").is_file() and (out / "report.md").is_file()
    assert all(p.exists() for p in written.values())


def test_a_thumbnail_per_kept_mesh_and_missing_ones_noted(report, records, source):
    out, _ = report
    kept, missing = set(), set()
    for (spec, ev), recs in run_groups(records).items():
        paths = [r["mesh_path"] for r in recs if r.get("mesh_path")]
        if paths:
            (kept if (SOURCES[source][0].parent / paths[0]).exists() else missing).add((spec, ev))
    pngs = list((out / "thumbnails").glob("*.png"))
    assert kept and len(pngs) == len(kept)
    text = (out / "report.md").read_text(encoding="utf-8")
    for spec, ev in missing:
        assert f"{spec} / {ev}: mesh missing" in text


@pytest.mark.parametrize("table, spec_col, key, suffix", [
    ("sheng_table1", "Scene", "wall_s", " (s)"),
    ("sheng_table2", "Case", "wall_s", " (s)"),
    ("sheng_table3", "Scene", "tris_out", ""),
    ("sheng_memory", "Scene", "peak_mem_mb", " (MB)"),
    ("barki_table1", "Case", "wall_s", " (s)"),
    ("barki_table2", "Case", "wall_s", " (s)"),
    ("barki_table4", "Case", "hausdorff", ""),
])
def test_table_numbers_are_the_medians_of_the_records(report, records, source, table, spec_col,
                                                     key, suffix):
    out, _ = report
    groups = run_groups(records)
    evaluators = sorted({ev for _, ev in groups})
    header, rows = read_md_table(out / "tables" / f"{table}.md")
    assert rows, f"{table} has no rows"
    checked = 0
    for row in rows:
        spec = row[spec_col]
        if not spec:  # a published row with no matching case here
            continue
        for ev in evaluators:
            cell = row[f"{ev}{suffix}"]
            recs = groups.get((spec, ev))
            if not recs:
                assert cell == "—", f"{table} {spec} {ev}: {cell!r} for a case not run"
                continue
            assert_cell(cell, recs, lambda r: r.get(key), f"{table} {spec} {ev}")
            checked += 1
    # the recorded run has no real-model pair: its Barki tables say so instead of a number
    assert checked or (source == "recorded" and table.startswith("barki"))


def test_ncsg_phases_are_the_medians_of_the_records(report, records):
    out, _ = report
    groups = run_groups(records)
    _, rows = read_md_table(out / "tables" / "sheng_table1.md")
    from csgbench.harness.report.sheng import PHASE_GROUPS
    phases = {f"ncsg {i + 1}: {name} (s)": keys for i, (name, keys) in enumerate(PHASE_GROUPS)}
    for row in rows:
        recs = groups[(row["Scene"], "ncsg")]
        for header, keys in phases.items():
            assert_cell(row[header], recs,
                        lambda r: sum(r["phases"][k] for k in keys if k in r["phases"])
                        if r.get("phases") else None,
                        f"phase {header} of {row['Scene']}")


def test_summary_has_every_run_with_its_status_and_reason(report, records):
    out, _ = report
    groups = run_groups(records)
    _, rows = read_md_table(out / "tables" / "summary.md")
    by_key = {(r["Case"], r["Evaluator"]): r for r in rows}
    assert set(by_key) == set(groups)
    for key, recs in groups.items():
        row = by_key[key]
        assert row["Repeats"] == str(len(recs))
        statuses = [r["status"] for r in recs]
        if set(statuses) == {"ok"}:
            assert row["Status"].startswith("ok")
            assert_cell(row["Median compute (s)"], recs, lambda r: r["wall_s"], f"median {key}")
            minimum = min(r["wall_s"] for r in recs)
            assert math.isclose(leading_number(row["Min compute (s)"]), minimum, rel_tol=6e-3)
        else:
            for s in set(statuses) - {"ok"}:
                assert MARKS[s] in row["Status"], f"{key}: {row['Status']!r} hides {s}"
            for r in recs:
                if r["status"] != "ok" and r.get("error"):
                    assert r["error"] in row["Reason"], f"{key}: reason missing"


def test_the_sample_exercises_every_mark(report):
    out, _ = report
    text = (out / "tables" / "summary.md").read_text(encoding="utf-8")
    for mark in ("TLE", "MLE", "Fail", "unsupported"):
        assert mark in text
    sheng2 = (out / "tables" / "sheng_table2.md").read_text(encoding="utf-8")
    assert "| TLE |" in sheng2 and "(TLE 1/3)" in sheng2


def e2e(r: dict) -> float | None:
    """convert_s + wall_s of one repeat, None when either is missing."""
    if r.get("wall_s") is None or r.get("convert_s") is None:
        return None
    return r["wall_s"] + r["convert_s"]


def published_csv(name: str) -> list[dict[str, str]]:
    import csv
    path = Path(__file__).parents[1] / "harness" / "report" / "published" / f"{name}.csv"
    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_ratios_here_are_ratios_of_the_medians(report, records, source):
    """Both ratios here (compute only and end to end) are ratios of the medians, and a row
    whose ratio is over 2x from the paper's (either way) says so for exactly that ratio."""
    if source == "recorded":
        pytest.skip("the recorded run has none of the papers' scenes to compare")
    out, _ = report
    groups = run_groups(records)
    header, rows = read_md_table(out / "tables" / "sheng_table2_ratios.md")
    paper = {float(r["spheres"]): r for r in published_csv("sheng2018_table2")}
    checked = flagged = 0
    for row in rows:
        spec = row["Case here"]
        for num_ev, paper_key, printed in (("libigl-nary", "libigl_s", "LibiGL"),
                                           ("cgal-nef", "cgal_nef_s", "CGAL Nef")):
            label = f"{num_ev} / ncsg"
            if spec == "—":
                assert row[f"{label} (here, compute only)"] == "—"
                assert row[f"{label} (here, end to end)"] == "—"
                continue
            prow = paper[float(row["Spheres"])]
            p = (float(prow[paper_key]) / float(prow["ours_s"])) if prow[paper_key] else None
            if p is not None:
                assert math.isclose(leading_number(row[f"{printed} / Sheng (paper)"]), p,
                                    rel_tol=6e-3)
            for what, get in (("compute only", lambda r: r["wall_s"]), ("end to end", e2e)):
                num = ok_median(groups[(spec, num_ev)], get)
                den = ok_median(groups[(spec, "ncsg")], get)
                cell = row[f"{label} (here, {what})"]
                if num is None or den is None:   # TLE or failed: a bound or n/a, no number
                    assert not re.match(r"^\d", cell), cell
                    continue
                assert math.isclose(leading_number(cell.rstrip("×")), num / den, rel_tol=6e-3)
                checked += 1
                apart = p is not None and max(p / (num / den), (num / den) / p) > 2
                note = [n for n in row["Paper vs here"].split("; ") if n.startswith(label + ":")]
                said = bool(note) and f"({what})" in note[0]
                assert said == apart, (spec, num_ev, what, num / den, p, row["Paper vs here"])
                flagged += apart
    assert checked
    assert flagged, "the sample has a ratio over 2x from the paper's: it must be flagged"
    # The paper's ratio is computed from the published table, e.g. LibiGL / ours at n = 100.
    assert rows[0]["LibiGL / Sheng (paper)"] == f"{25.53 / 1.38:.3g}×"


def test_barki_ratios_sum_union_and_intersection_both_ways(report, records, source):
    if source == "recorded":
        pytest.skip("the recorded run has no real-model pair")
    out, _ = report
    groups = run_groups(records)
    _, rows = read_md_table(out / "tables" / "barki_table1_ratios.md")
    checked = 0
    for row in rows:
        if row["Cases here"] == "—":
            continue
        specs = [s for s in row["Cases here"].split("; ")
                 if any(f"op={op}" in s for op in ("union", "intersection"))]
        for what, get in (("compute only", lambda r: r["wall_s"]), ("end to end", e2e)):
            num = sum(ok_median(groups[(s, "cgal-nef")], get) for s in specs)
            den = sum(ok_median(groups[(s, "ncsg")], get) for s in specs)
            cell = row[f"cgal-nef / ncsg (here, {what})"]
            assert math.isclose(leading_number(cell), num / den, rel_tol=6e-3), (what, cell)
            checked += 1
    assert checked


@pytest.mark.parametrize("table", ["sheng_table1", "sheng_table2", "barki_table1",
                                   "barki_table2", "summary", "sheng_table1_ratios",
                                   "sheng_table2_ratios", "barki_table1_ratios",
                                   "barki_table2_ratios"])
def test_every_table_of_times_says_what_it_times(report, table):
    out, _ = report
    text = (out / "tables" / f"{table}.md").read_text(encoding="utf-8")
    assert "compute only" in text.lower() or "Compute only" in text
    if table.endswith("_ratios") or table == "summary":
        assert "end to end" in text
    if table.endswith("_ratios"):
        assert "Nef polyhedra" in text        # what the paper's Nef times likely include


def test_summary_end_to_end_is_the_median_of_the_sums(report, records):
    out, _ = report
    groups = run_groups(records)
    _, rows = read_md_table(out / "tables" / "summary.md")
    checked = 0
    for row in rows:
        recs = groups[(row["Case"], row["Evaluator"])]
        expected = ok_median(recs, e2e)
        if expected is None or not row["Median end to end (s)"][:1].isdigit():
            continue
        assert math.isclose(leading_number(row["Median end to end (s)"]), expected,
                            rel_tol=6e-3, abs_tol=1e-12)
        checked += 1
    assert checked


def test_identity_pass_rates_count_the_verdicts(report, records):
    out, _ = report
    counts: dict[tuple[str, str], dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for r in records:
        if r.get("kind") == "identity":
            counts[(r["law"], r["evaluator"])][r["verdict"]] += 1
    _, rows = read_md_table(out / "tables" / "identity_laws.md")
    by_law = {r["Law"]: r for r in rows}
    for (law, ev), c in counts.items():
        decided = c["pass"] + c["fail"] + c["error"]
        cell = by_law[law][ev]
        if decided:
            assert f"({c['pass']}/{decided})" in cell, cell
        else:
            assert cell.startswith("unsupported"), cell


def test_topology_table_follows_the_evidence(report, source):
    if source == "recorded":
        pytest.skip("the recorded run has no Table 5 family")
    out, _ = report
    _, rows = read_md_table(out / "tables" / "barki_table5.md")
    by_row = {r["Topology"]: r for r in rows}
    # Families without records show as missing, never as a verdict.
    assert by_row["Combinatorial opening"]["ncsg"] == "—"
    # manifold3d's identity tests on the unbounded family were all rejected.
    assert by_row["Unboundedness"]["manifold3d"].startswith("NO2")
    assert by_row["Unboundedness"]["ncsg"].startswith("YES")


def test_published_tables_are_shown_as_published(report):
    out, _ = report
    _, rows = read_md_table(out / "tables" / "sheng_table1_published.md")
    ring = rows[0]
    assert ring["Example"] == "Ring" and ring["LibiGL (s)"] == "57.9" and ring["Campen–Kobbelt (s)"] == "TLE"
    md = (out / "tables" / "sheng_table1_published.md").read_text(encoding="utf-8")
    assert "i5-4200D" in md
    assert "3.4 GHz" in (out / "tables" / "barki_table1_published.md").read_text(encoding="utf-8")


def test_html_is_self_contained_with_decodable_images(report, records):
    out, _ = report
    html = (out / "index.html").read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//|file:)""", html)
    assert "<link" not in html and "<script" not in html
    srcs = re.findall(r"<img[^>]*\ssrc=\"([^\"]*)\"", html)
    assert len(srcs) == len(re.findall(r"<img\b", html))
    assert len(srcs) >= len(FIGURES)
    for src in srcs:
        assert src.startswith("data:image/png;base64,"), src[:40]
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
    run = next(r for r in records if r.get("kind", "run") == "run")
    for fact in (run["machine"]["cpu"], run["git_commit"], run["libs"]["manifold3d"],
                 run["timestamp"][:10], COMMAND):
        assert fact in html, fact


def test_latex_tables_compile(report, tmp_path):
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        pytest.skip("pdflatex not found: install Debian's texlive-latex-base and "
                    "texlive-latex-recommended (booktabs)")
    out, _ = report
    body = "\n".join(f"\\section*{{\\detokenize{{{p.name}}}}}\n\\input{{{p.as_posix()}}}\n"
                     for p in sorted((out / "tables").glob("*.tex")))
    doc = tmp_path / "tables.tex"
    doc.write_text("\\documentclass{article}\n\\usepackage{booktabs}\n\\begin{document}\n"
                   + body + "\\end{document}\n", encoding="utf-8")
    proc = subprocess.run([pdflatex, "-interaction=nonstopmode", "-halt-on-error", doc.name],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert (tmp_path / "tables.pdf").stat().st_size > 0


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


_IMAGE_PROBE = """<script>window.addEventListener('load',function(){
var imgs=Array.prototype.slice.call(document.images);
var bad=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);}).map(function(i){return i.alt;});
document.body.setAttribute('data-images',String(imgs.length));
document.body.setAttribute('data-broken',JSON.stringify(bad));});</script>"""


def test_page_loads_in_headless_chromium(report, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("chromium not found: install Debian's chromium")
    out, _ = report
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]
    shot = tmp_path / "page.png"
    proc = subprocess.run([browser, *flags, f"--screenshot={shot}", "--window-size=1280,2000",
                           (out / "index.html").resolve().as_uri()],
                          capture_output=True, text=True, timeout=180)
    assert shot.is_file() and shot.stat().st_size > 10000, proc.stderr[-2000:]
    console = [ln for ln in proc.stderr.splitlines() if ":CONSOLE" in ln]
    assert not console, console
    # A copy of the page with a probe that records, after load, the images that did not decode.
    probe = tmp_path / "probe.html"
    probe.write_text((out / "index.html").read_text(encoding="utf-8")
                     .replace("</body>", _IMAGE_PROBE + "</body>"), encoding="utf-8")
    proc = subprocess.run([browser, *flags, "--dump-dom", probe.as_uri()],
                          capture_output=True, text=True, timeout=180)
    n_images = re.search(r'data-images="(\d+)"', proc.stdout)
    broken = re.search(r'data-broken="([^"]*)"', proc.stdout)
    assert n_images and broken, proc.stderr[-2000:]
    assert int(n_images.group(1)) >= len(FIGURES)
    assert broken.group(1) == "[]", f"images that did not decode: {broken.group(1)}"
    console = [ln for ln in proc.stderr.splitlines() if ":CONSOLE" in ln]
    assert not console, console


# ---------------------------------------------------------------------------------------
# Generality: other shapes of results files

def _write(path: Path, recs: list[dict]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in recs), encoding="utf-8")
    return path


def test_report_builds_from_an_empty_file(tmp_path):
    written = build_report([_write(tmp_path / "empty.jsonl", [])], tmp_path / "out")
    assert (tmp_path / "out" / "index.html").is_file()
    _, rows = read_md_table(tmp_path / "out" / "tables" / "summary.md")
    assert rows and rows[0]["Case"].startswith("no run records")
    assert all(p.exists() for p in written.values())


def test_thread_variants_get_their_own_columns(tmp_path, records, source):
    if source == "recorded":
        pytest.skip("built on the sample's cube_sphere_sphere records")
    base = [r for r in records if r.get("case_spec") == "cube_sphere_sphere" and r["evaluator"] == "ncsg"]
    recs = []
    for t in (1, 2):
        for r in base:
            recs.append(dict(r, threads_requested=t, threads=t, mesh_path=None,
                             wall_s=r["wall_s"] / t))
    build_report([_write(tmp_path / "threads.jsonl", recs)], tmp_path / "out")
    header, rows = read_md_table(tmp_path / "out" / "tables" / "sheng_table3.md")
    assert "ncsg[t=1]" in header and "ncsg[t=2]" in header
    _, rows = read_md_table(tmp_path / "out" / "tables" / "sheng_table1.md")
    expected = float(np.median([r["wall_s"] / 2 for r in base]))
    assert math.isclose(leading_number(rows[0]["ncsg[t=2] (s)"]), expected, rel_tol=6e-3)


def test_a_run_with_no_ok_repeat_never_shows_a_number(tmp_path, records):
    recs = [dict(r, status="tle", wall_s=600.0, error="over the time limit", timeout_s=600.0)
            for r in records if r.get("case_spec") == "bigcylinder:n=28"]
    build_report([_write(tmp_path / "tle.jsonl", recs)], tmp_path / "out")
    _, rows = read_md_table(tmp_path / "out" / "tables" / "sheng_table1.md")
    for header, cell in rows[0].items():
        if header.endswith("(s)"):
            assert cell == "TLE", (header, cell)


def test_barki_table2_exact_column_says_whether_p_came_back(tmp_path):
    """Cells from ``exact_match``: = P, ≠ P with the count, not checked, or the run's mark."""
    base = {"kind": "run", "case": "equivalent", "case_spec": "equivalent:model=spot,op=intersection",
            "params": {"model": "spot", "op": "intersection"}, "repeat": 0, "wall_s": 0.5}
    recs = [dict(base, evaluator="ncsg", status="ok", exact_match=True,
                 exact_match_detail="all 5856 triangles identical"),
            dict(base, evaluator="manifold3d", status="ok", exact_match=False,
                 exact_match_detail="12 of 5856 triangles differ"),
            dict(base, evaluator="libigl", status="ok", exact_match=None,
                 exact_match_detail="output mesh not kept"),
            dict(base, evaluator="cgal-nef", status="tle", wall_s=None, error="time limit")]
    src = tmp_path / "eq.jsonl"
    src.write_text("".join(json.dumps(r) + "\n" for r in recs))
    build_report([src], tmp_path / "rep")
    cols, rows = read_md_table(tmp_path / "rep" / "tables" / "barki_table2_exact.md")
    (row,) = rows
    assert row["ncsg"] == "= P"
    assert row["manifold3d"].startswith("≠ P") and "12 of 5856" in row["manifold3d"]
    assert row["libigl"].startswith("not checked")
    assert "TLE" in row["cgal-nef"]


def test_header_warns_when_an_evaluators_library_version_differs(tmp_path):
    base = {"kind": "run", "case": "c", "case_spec": "c", "params": {}, "repeat": 0,
            "status": "ok", "wall_s": 0.1}
    recs = [dict(base, evaluator="manifold3d", evaluator_version="3.5.5"),
            dict(base, evaluator="manifold3d", evaluator_version="4.0.0", repeat=1),
            dict(base, evaluator="ncsg", evaluator_version="0.1.0")]
    build_report([_write(tmp_path / "mixed.jsonl", recs)], tmp_path / "out")
    md = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    html = (tmp_path / "out" / "index.html").read_text(encoding="utf-8")
    for text in (md, html):
        assert "more than one version" in text
        assert "manifold3d 3.5.5, 4.0.0" in text
        assert "ncsg 0.1.0." not in text.split("more than one version")[1].split("\n")[0]


def test_header_has_no_version_warning_for_one_version_each(tmp_path):
    base = {"kind": "run", "case": "c", "case_spec": "c", "params": {}, "repeat": 0,
            "status": "ok", "wall_s": 0.1, "evaluator": "manifold3d", "evaluator_version": "4.0.0"}
    build_report([_write(tmp_path / "one.jsonl", [base, dict(base, repeat=1)])], tmp_path / "out")
    assert "more than one version" not in (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
