"""ncsg on one thread, whatever the sweep's ``--threads`` (the registry name ``ncsg-1t``):
beside ``ncsg`` (all CPUs) in one run, it gives the 1-vs-all-threads figures of issue #16
without a second sweep. The record's ``threads`` field says what ncsg used."""
from __future__ import annotations

from csgbench.harness.tree import Node

from .adapter import Flat, Ncsg

__all__ = ["NcsgOneThread"]


class NcsgOneThread(Ncsg):
    name = "ncsg-1t"
    description = "ncsg with threads=1 (the single-thread baseline of its parallel phases)"

    def prepare(self, tree: Node, threads: int | None = None) -> Flat:
        return super().prepare(tree, 1)
