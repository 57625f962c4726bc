"""Where the corpora of scenes written by others are: the thingiCSG collection (QuickCSG's
benchmark scenes and OpenSCAD programs), read in place, never copied into the repo."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["thingicsg_dir", "THINGICSG_PREFIX"]

#: a case's file path starting with this is relative to :func:`thingicsg_dir` (so that specs
#: of the suites read the same on every machine, like model names do)
THINGICSG_PREFIX = "thingicsg/"


def thingicsg_dir() -> Path:
    """``$CSGBENCH_THINGICSG``, else ``<repo>/../shared/thingicsg``."""
    env = os.environ.get("CSGBENCH_THINGICSG")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent.parent / "shared" / "thingicsg"
