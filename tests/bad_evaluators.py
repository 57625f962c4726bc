"""Deliberately bad evaluators, for testing that the harness contains them.

They are named by path (``tests.bad_evaluators:Hang``) wherever an evaluator name is taken.
"""
from __future__ import annotations

import ctypes
import os
import time

import numpy as np

from csgbench.harness.evaluator import Capabilities, Evaluator, Result
from csgbench.harness.tree import primitives


class _Base(Evaluator):
    capabilities = Capabilities(nary=True, complement=True, unbounded_input=True)

    def version(self) -> str:
        return "test"


class Hang(_Base):
    """Never returns."""
    name = "hang"

    def compute(self, prepared):
        while True:
            time.sleep(1.0)


class Crash(_Base):
    """Dies of a segmentation fault inside the evaluation, as a C++ library might."""
    name = "crash"

    def compute(self, prepared):
        ctypes.string_at(0)  # reads address 0: SIGSEGV


class Hog(_Base):
    """Allocates memory without end, touching every page so it is resident."""
    name = "hog"

    def compute(self, prepared):
        blocks = []
        while True:
            blocks.append(np.ones(32 * 2**20 // 8))  # 32 MB, written so it is resident


class Raises(_Base):
    """Raises an exception of its own."""
    name = "raises"

    def compute(self, prepared):
        raise RuntimeError("library says no")


class FirstOperand(_Base):
    """Returns its first primitive unchanged: quick, and wrong for most trees."""
    name = "first-operand"

    def compute(self, prepared):
        p = primitives(prepared)[0]
        return Result(p.V, p.F, unbounded=False, threads=1)


class Exits(_Base):
    """Ends the process with an exit code, without a response."""
    name = "exits"

    def compute(self, prepared):
        os._exit(3)
