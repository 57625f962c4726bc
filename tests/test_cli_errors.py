"""User errors on the command line: one clear line and exit code 2, never a traceback, and
names checked before any work in every command."""
import subprocess
import sys
from pathlib import Path

import pytest

from csgbench.harness.tree import format_tree, parse_tree, primitives

REPO = Path(__file__).resolve().parent.parent


def _cli(tmp_path, *args):
    p = subprocess.run([sys.executable, "-m", "csgbench.harness.cli", *args], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300,
                       env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    return p.returncode, p.stdout, p.stderr


@pytest.mark.parametrize("args, words", [
    (["run", "--case", "files:tree=(cube.obj - sphere.obj"], "expected ')' at column 22"),
    (["run", "--case", "files:tree=a.obj ^ b.obj"], "unexpected '^'"),
    (["run", "--case", "files:tree="], "found end of text"),
    (["run", "--case", "files:tree=nothere.obj"], "mesh file 'nothere.obj' not found"),
    (["run", "--case", "nosuch"], "unknown case 'nosuch'"),
    (["run", "--case", "ring_spheres:n=x"], "bad value 'x' for n"),
    (["run", "--case", "ring_spheres:zz=1"], "has no parameter(s) zz"),
    (["run", "--case", "ring_spheres", "--evaluator", "ncsg,bogus"], "unknown evaluator 'bogus'"),
    (["bench", "--evaluator", "nope"], "unknown evaluator 'nope'"),
    (["identities", "--count", "2", "--evaluator", "ncsg,nope"], "unknown evaluator 'nope'"),
    (["random-trees", "--count", "60", "--evaluator", "ncsg,nope"], "unknown evaluator 'nope'"),
    (["random-trees", "--count", "2", "--oracle", "cgal-nef,ncsg"], "--oracle takes one"),
    (["report", "nofile.jsonl"], "results file 'nofile.jsonl' not found"),
])
def test_user_errors_are_one_line_and_exit_2(tmp_path, args, words):
    if args[0] in ("run", "bench", "identities", "random-trees"):
        args = args + ["--out", "r.jsonl"]
    rc, out, err = _cli(tmp_path, *args)
    assert rc == 2, (out, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"csgbench {args[0]}: ") and words in err, err
    # checked before any work: no record, no failure folder
    assert not (tmp_path / "r.jsonl").exists() or not (tmp_path / "r.jsonl").read_text()
    assert not (tmp_path / "failures").exists()


def test_an_unwritable_out_is_one_line(tmp_path):
    (tmp_path / "adir").mkdir()
    rc, _, err = _cli(tmp_path, "run", "--case", "ring_spheres", "--evaluator", "ncsg",
                      "--out", "adir")
    assert rc == 2 and "is a folder" in err and "Traceback" not in err


def test_deep_and_wide_trees_parse_iteratively():
    deep = "(" * 500 + "a" + "".join(f" + b{i})" for i in range(500))
    t = parse_tree(deep)
    assert len(primitives(t)) == 501
    text = format_tree(t)
    assert format_tree(parse_tree(text)) == text and text.count("(") == 499
    wide = " + ".join(f"p{i}" for i in range(500))
    assert len(parse_tree(wide).children) == 500
    nots = parse_tree("~" * 600 + "a")
    assert format_tree(nots) == "~" * 600 + "a"
