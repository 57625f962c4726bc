"""`csgbench compare`: verdicts on hand-made runs with known medians and spreads, status
changes, warnings, commit splitting, output formats and exit codes.

The expected ratios are computed here from the lists of times with numpy, not with the
module's code; the verdicts follow from how the runs were made (a 2× slowdown with a 1 %
spread cannot be "same"; a 3 % change inside a 10 % spread cannot be "slower").
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from csgbench.harness.cli import main
from csgbench.harness.compare import CompareError, compare_files, compare_records
from csgbench.harness.compare_render import render

MACHINE = {"host": "vm", "cpu": "AMD EPYC", "n_cpus": 2, "mem_gb": 23.5, "os": "Linux",
           "python": "3.11.7"}
LIBS = {"numpy": "2.4.6", "manifold3d": "4.0.0", "csgbench": "0.1.0"}
BASE_COMMIT = "2e4d964" + "a" * 33
NEW_COMMIT = "1142af2" + "b" * 33

# (case, evaluator) -> base walls, new walls (seconds), all ok
TIGHT = [1.00, 1.01, 0.99, 1.02, 1.00]                    # 1 % spread
NOISY = [1.00, 1.10, 0.90, 1.06, 0.94]                    # 10 % spread
TIMES = {
    ("ring_spheres:n=25", "ncsg"): (TIGHT, [2 * t for t in [1.01, 0.99, 1.00, 1.02, 1.00]]),
    ("ring_spheres:n=25", "manifold3d"): (NOISY, [1.03 * t for t in reversed(NOISY)]),
    ("bigcylinder:n=28", "ncsg"): (TIGHT, [0.5 * t for t in TIGHT]),
}


def rec(case, evaluator, repeat, wall, status="ok", commit=NEW_COMMIT, convert=0.01, mem=10.0,
        machine=MACHINE, libs=LIBS, **extra):
    r = {"kind": "run", "case": case.split(":")[0], "case_spec": case, "evaluator": evaluator,
         "repeat": repeat, "status": status, "wall_s": wall if status == "ok" else None,
         "convert_s": convert if status == "ok" else None,
         "peak_mem_mb": mem if status == "ok" else None,
         "error": None if status == "ok" else f"{status}: boom", "git_commit": commit,
         "machine": machine, "libs": libs, "evaluator_version": libs.get(evaluator, "0.1"),
         "timestamp": f"2026-12-18T02:{repeat:02d}:00+00:00", "threads_requested": None}
    r.update(extra)
    return r


def make_runs(base_kw=None, new_kw=None):
    base_kw, new_kw = base_kw or {}, new_kw or {}
    base, new = [], []
    for (case, ev), (tb, tn) in TIMES.items():
        base += [rec(case, ev, i, t, commit=BASE_COMMIT, **base_kw) for i, t in enumerate(tb)]
        new += [rec(case, ev, i, t, **new_kw) for i, t in enumerate(tn)]
    # ok -> fail, and tle -> ok
    base += [rec("cube_sphere_sphere", "ncsg", i, 0.02, commit=BASE_COMMIT, **base_kw)
             for i in range(5)]
    new += [rec("cube_sphere_sphere", "ncsg", i, None, status="fail", **new_kw) for i in range(5)]
    base += [rec("cube_sphere_sphere", "manifold3d", i, None, status="tle", commit=BASE_COMMIT,
                 **base_kw) for i in range(5)]
    new += [rec("cube_sphere_sphere", "manifold3d", i, 0.004, **new_kw) for i in range(5)]
    # only in one run
    base += [rec("ring_spheres:n=50", "ncsg", 0, 0.3, commit=BASE_COMMIT, **base_kw)]
    return base, new


def write(path: Path, records) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return path


@pytest.fixture
def files(tmp_path):
    base, new = make_runs()
    return write(tmp_path / "base.jsonl", base), write(tmp_path / "new.jsonl", new)


def by_key(cmp):
    return {(r.spec, r.column): r for r in cmp.rows}


def test_verdicts_follow_the_medians_and_the_spread(files):
    cmp = compare_files(files)
    rows = by_key(cmp)
    for key, (tb, tn) in TIMES.items():
        assert rows[key].ratio == pytest.approx(np.median(tn) / np.median(tb), rel=1e-12)
        lo, hi = rows[key].interval
        assert lo <= rows[key].ratio <= hi
    slow = rows[("ring_spheres:n=25", "ncsg")]
    assert slow.verdict == "regressed" and slow.interval[0] > 1.9
    noisy = rows[("ring_spheres:n=25", "manifold3d")]
    assert noisy.verdict == "same"
    assert noisy.interval[0] < 1.0 < noisy.interval[1]        # the noise hides 3 %
    assert rows[("bigcylinder:n=28", "ncsg")].verdict == "improved"
    assert cmp.only_base == [("ring_spheres:n=50", "ncsg")]
    assert cmp.has_regression


def test_a_3_percent_change_with_tight_repeats_is_real_but_under_the_threshold():
    tb = [1.000, 1.001, 0.999, 1.000, 1.002]
    base = [rec("c", "ncsg", i, t, commit=BASE_COMMIT) for i, t in enumerate(tb)]
    new = [rec("c", "ncsg", i, 1.03 * t) for i, t in enumerate(tb)]
    (row,) = compare_records(base, new).rows
    assert row.interval[0] > 1.0          # different, but not by 5 %
    assert row.verdict == "same"
    (row,) = compare_records(base, new, threshold=1.02).rows
    assert row.verdict == "regressed"


def test_status_changes_are_listed_first_and_ok_to_fail_is_a_regression(files):
    cmp = compare_files(files)
    changes = {(c.spec, c.column): c for c in cmp.status_changes}
    fail = changes[("cube_sphere_sphere", "ncsg")]
    assert (fail.base, fail.new, fail.regression) == ("ok", "Fail", True)
    assert "fail: boom" in fail.reason
    tle = changes[("cube_sphere_sphere", "manifold3d")]
    assert (tle.base, tle.new, tle.regression) == ("TLE", "ok", False)
    text = render(cmp, "text")
    assert text.index("Status changes") < text.index("new / base, compute only")
    assert text.index("cube_sphere_sphere") < text.index("ring_spheres:n=25")


def test_few_repeats_give_no_verdict():
    base = [rec("c", "ncsg", i, t, commit=BASE_COMMIT) for i, t in enumerate([1.0, 1.0])]
    new = [rec("c", "ncsg", i, t) for i, t in enumerate([2.0, 2.0])]
    (row,) = compare_records(base, new).rows
    assert row.ratio == 2.0 and row.verdict == "few repeats"


def test_end_to_end_adds_the_conversion():
    base = [rec("c", "cgal-nef", i, 1.0 + 0.01 * i, convert=1.0, commit=BASE_COMMIT)
            for i in range(5)]
    new = [rec("c", "cgal-nef", i, 1.0 + 0.01 * i, convert=3.0) for i in range(5)]
    (wall,) = compare_records(base, new, metric="wall").rows
    (e2e,) = compare_records(base, new, metric="e2e").rows
    assert wall.verdict == "same" and wall.ratio == pytest.approx(1.0)
    assert e2e.ratio == pytest.approx((3.0 + 1.02) / (1.0 + 1.02))
    assert e2e.verdict == "regressed"
    # a missing conversion time is not taken as zero
    new_missing = [dict(r, convert_s=None) for r in new]
    (row,) = compare_records(base, new_missing, metric="e2e").rows
    assert row.ratio is None and row.verdict == "n/a"


def test_intervals_are_seeded_per_row(files):
    a = by_key(compare_files(files))
    b = by_key(compare_files(files, evaluators=["ncsg"]))
    key = ("ring_spheres:n=25", "ncsg")
    assert a[key].interval == b[key].interval
    assert ("ring_spheres:n=25", "manifold3d") not in b


def test_one_file_split_by_commit_gives_the_same_comparison(files, tmp_path):
    both = write(tmp_path / "both.jsonl",
                 [json.loads(x) for f in files for x in f.read_text().splitlines()])
    split = compare_files([both], base_commit="2e4d964", new_commit="1142af2")
    two = compare_files(files)
    assert [(r.spec, r.column, r.ratio, r.interval, r.verdict) for r in split.rows] == \
        [(r.spec, r.column, r.ratio, r.interval, r.verdict) for r in two.rows]
    # without the split, the mix of two commits in one side is a warning
    mixed = compare_files([both, files[1]])
    assert any("2 commits" in w for w in mixed.warnings)
    with pytest.raises(CompareError, match="--base-commit and --new-commit"):
        compare_files([both])
    with pytest.raises(CompareError, match="no records of commit 'deadbee'.*2e4d964"):
        compare_files([both], base_commit="deadbee", new_commit="1142af2")


def test_machines_and_library_versions_that_differ_are_warned(tmp_path):
    other = dict(MACHINE, host="laptop", cpu="Intel i5")
    base, new = make_runs(base_kw={"libs": dict(LIBS, manifold3d="3.5.5")},
                          new_kw={"machine": other})
    cmp = compare_records(base, new)
    text = "\n".join(cmp.warnings)
    assert "machines differ" in text and "laptop" in text
    assert "manifold3d 3.5.5 → 4.0.0" in text
    assert "numpy" not in text
    assert "warning: machines differ" in render(cmp, "text")
    same = compare_records(*make_runs())
    assert same.warnings == []


def test_markdown_and_html_hold_the_same_rows(files):
    cmp = compare_files(files)
    md, html = render(cmp, "md"), render(cmp, "html")
    for r in cmp.rows:
        assert f"| {r.spec} | {r.column} |" in md
        assert r.spec.split(",")[0] in html
    assert "compute only (wall_s)" in md and "compute only (wall_s)" in html
    assert html.startswith("<!DOCTYPE html>") and "<script" not in html


# ---------------------------------------------------------------------------------------
# Exit codes, through the command line

def test_exit_codes(files, tmp_path, capsys):
    base, new = map(str, files)
    assert main(["compare", base, new]) == 0
    out = capsys.readouterr().out
    assert "slower" in out and "faster" in out and "Summary: 1 slower, 1 faster, 1 same" in out
    assert main(["compare", base, new, "--fail-on-regression"]) == 1
    # no slowdown among manifold3d's rows, and tle -> ok is no regression
    assert main(["compare", base, new, "--evaluator", "manifold3d", "--fail-on-regression"]) == 0
    capsys.readouterr()
    assert main(["compare", base, str(tmp_path / "missing.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "new results file not found" in err
    assert main(["compare", base, new, "--evaluator", "nosuch"]) == 2
    assert main(["compare", base, new, "--threshold", "0.05"]) == 2
    out_file = tmp_path / "cmp.md"
    assert main(["compare", base, new, "--format", "md", "--out", str(out_file)]) == 0
    assert out_file.read_text().startswith("## csgbench compare")


def test_user_errors_print_one_line_without_a_traceback(files, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "csgbench.harness.cli", "compare", str(files[0]),
                           "--base-commit", "nosuch", "--new-commit", "1142af2"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0
    assert "no records of commit 'nosuch'" in proc.stderr
