"""Starting `csgbench cluster local` in its own process group for the Dask tests, and reading
the scheduler address it prints."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def repo_env(**extra) -> dict:
    """The environment of a subprocess that imports this checkout's packages."""
    return dict(os.environ, PYTHONPATH=str(REPO), **extra)


def start_local_cluster(folder: Path, args: list[str], scheme: str = "tcp",
                        timeout_s: float = 90) -> tuple[subprocess.Popen, str | None, Path]:
    """``csgbench cluster local ARGS`` with its output in ``folder/cluster.log``: the process,
    the scheduler address it printed within ``timeout_s`` (None if none), and the log."""
    log = folder / "cluster.log"
    with open(log, "wb") as fh:  # the child keeps its own copy of the descriptor
        proc = subprocess.Popen([sys.executable, "-m", "csgbench.harness.cli", "cluster", "local", *args],
                                env=repo_env(), cwd=folder, stdout=fh,
                                stderr=subprocess.STDOUT, start_new_session=True)
    pattern = re.compile(rf"csgbench cluster: scheduler ({scheme}://[0-9.]+:\d+)")
    address, deadline = None, time.time() + timeout_s
    while address is None and time.time() < deadline and proc.poll() is None:
        m = pattern.search(log.read_text())
        address = m.group(1) if m else None
        time.sleep(0.2)
    return proc, address, log
