"""The verdict on one identity for one evaluator: do both sides denote the same set?

Verdicts:

* ``pass`` -- both sides were evaluated and denote the same regularized set: the same
  unbounded flag, both outputs closed and oriented, symmetric Hausdorff distance at most
  ``tol`` times the bounding-box diagonal, relative volume difference at most ``tol``. An
  empty mesh is ∅ with ``unbounded=False`` and E³ with ``unbounded=True``; the two are told
  apart, and an empty side never matches a non-empty one.
* ``fail`` -- both sides were evaluated and differ; ``checks_failed`` lists the checks that
  tripped (``closed``, ``oriented``, ``unbounded``, ``emptiness``, ``hausdorff``, ``volume``)
  and ``reason`` says which side and by how much.
* ``unsupported`` -- the evaluator cannot express a side (e.g. manifold3d and an unbounded
  tree), or rejected an operand outside what it declares it takes (a non-manifold operand
  without ``nonmanifold_input``; an operand the harness itself finds defective, such as a
  combinatorially open mesh, refused with an error). Reported, never counted as a pass:
  Barki's Table 5 "NO2".
* ``error`` -- a crash, a time or memory limit, or an exception on an input the evaluator
  should take; also a failed comparison.
* ``skipped`` -- the operands could not be made here (a missing model); no evaluator ran.

The distances are :func:`csgbench.harness.metrics.compare`'s (the definitions every sweep shares),
computed in a worker (:func:`csgbench.harness.metrics.compare_files`), since the distance code can
crash like any other; the lhs is the result, the rhs the reference.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from .laws import CONSTANTS, E3, EMPTY

__all__ = ["VERDICTS", "SideOutcome", "classify_side", "constant_side", "judge", "CHECKS"]

VERDICTS = ("pass", "fail", "error", "unsupported", "skipped")
CHECKS = ("closed", "oriented", "unbounded", "emptiness", "hausdorff", "volume")

_ERRORS = ("crash", "tle", "mle", "fail", "unavailable")
_UNSUPPORTED = ("unsupported", "rejected")


@dataclass
class SideOutcome:
    """What became of one side.

    status : ``ok``; ``unsupported`` (the evaluator cannot express it); ``rejected`` (an
        operand outside the evaluator's declared input domain, refused with an error);
        ``fail`` (an exception); ``crash``, ``tle``, ``mle`` (the worker died, ran out of time
        or memory); ``unavailable``; ``const`` (a constant side, E³ or ∅).
    """
    status: str
    error: str | None = None
    defect: str | None = None            # the harness's objection to the input, if any
    wall_s: float | None = None
    tris: int | None = None
    closed: bool | None = None
    oriented: bool | None = None
    unbounded: bool | None = None
    volume: float | None = None
    mesh: str | None = None              # the output mesh file (npz), when ok
    const: str | None = None             # E3 / EMPTY for a constant side
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status in ("ok", "const")

    @property
    def empty(self) -> bool:
        return (self.tris or 0) == 0

    def label(self) -> str:
        """∅, E³, or a short description of the output."""
        if self.empty:
            return CONSTANTS[E3] if self.unbounded else CONSTANTS[EMPTY]
        return f"{self.tris} triangles{', unbounded' if self.unbounded else ''}"


def constant_side(const: str) -> SideOutcome:
    """The side of a complement law that is E³ or ∅: an empty mesh with the flag."""
    return SideOutcome("const", tris=0, closed=True, oriented=True, unbounded=const == E3,
                       volume=0.0, const=const)


def classify_side(iso_status: str, iso_error: str | None, measured: dict | None,
                  capabilities: dict, nonmanifold_operands: list[str] | None = None,
                  mesh: str | None = None) -> SideOutcome:
    """Turn a worker outcome of :func:`csgbench.harness.measure.evaluate_job` into a
    :class:`SideOutcome`.

    Parameters
    ----------
    iso_status, iso_error : the :class:`~csgbench.harness.isolation.IsolatedOutcome`'s status and error
    measured : what ``evaluate_job`` returned (``None`` unless ``iso_status == "ok"``)
    capabilities : the evaluator's :class:`~csgbench.harness.evaluator.Capabilities` as a dict
    nonmanifold_operands : names of this side's operands that are non-manifold
    mesh : where the output mesh was saved
    """
    if iso_status != "ok":
        st = {"fail": "crash"}.get(iso_status, iso_status)
        return SideOutcome(st, iso_error or iso_status)
    m = measured or {}
    status = m.get("status")
    defect = None
    error = m.get("error")
    if status == "invalid_input":
        defect = error
        status, error = m.get("evaluator_status"), m.get("evaluator_error")
        # "invalid_input": the library's own refusal (after the harness's, or alone)
        if status in ("fail", "unsupported", "invalid_input"):
            return SideOutcome("rejected", f"input outside the evaluator's domain ({defect}); "
                                           f"the evaluator refused it: {error}", defect,
                               m.get("wall_s"))
    if status == "fail" and nonmanifold_operands and not capabilities.get("nonmanifold_input"):
        return SideOutcome("rejected", f"non-manifold operand(s) {', '.join(nonmanifold_operands)}"
                                       f" and no nonmanifold_input capability; the evaluator "
                                       f"refused it: {error}", defect, m.get("wall_s"))
    if status == "ok":
        return SideOutcome("ok", None, defect, m.get("wall_s"), m.get("tris_out"),
                           m.get("closed"), m.get("oriented"), bool(m.get("unbounded")),
                           _num(m.get("volume")), mesh)
    if status in ("unsupported", "unavailable", "mle", "tle"):
        return SideOutcome(status, error, defect, m.get("wall_s"))
    return SideOutcome("fail", error or f"status {status}", defect, m.get("wall_s"),
                       extra={"traceback": m.get("traceback")} if m.get("traceback") else {})


def _num(v: Any) -> float | None:
    if v is None:
        return None
    if isinstance(v, str):
        return float(v)  # "inf" / "-inf" from JSON
    return float(v)


def _fmt(x: float | None) -> str:
    if x is None:
        return "?"
    return "inf" if math.isinf(x) else f"{x:.3g}"


def judge(lhs: SideOutcome, rhs: SideOutcome, tol: float,
          compare: Callable[[str, str], dict] | None = None) -> dict:
    """The verdict on ``lhs = rhs``.

    ``compare(lhs_mesh, rhs_mesh)`` returns :func:`csgbench.harness.metrics.compare_files`' dict (run
    it in a worker);
    it may raise ``RuntimeError`` for a failed comparison. Returns a dict with ``verdict``,
    ``reason``, ``checks_failed``, ``hausdorff``, ``hausdorff_rel``, ``volume_rel_diff``.
    """
    out: dict[str, Any] = {"verdict": None, "reason": None, "checks_failed": [],
                           "hausdorff": None, "hausdorff_rel": None, "volume_rel_diff": None,
                           "bbox_diagonal": None}
    bad = [(w, s) for w, s in (("lhs", lhs), ("rhs", rhs)) if s.status in _ERRORS]
    if bad:
        out["verdict"] = "error"
        out["reason"] = "; ".join(f"{w}: {s.status}: {_short(s.error)}" for w, s in bad)
        return out
    uns = [(w, s) for w, s in (("lhs", lhs), ("rhs", rhs)) if s.status in _UNSUPPORTED]
    if uns:
        out["verdict"] = "unsupported"
        out["reason"] = "; ".join(f"{w} {s.status}: {_short(s.error)}" for w, s in uns)
        return out
    if not (lhs.ok and rhs.ok):  # pragma: no cover - every status is handled above
        out["verdict"] = "error"
        out["reason"] = f"unexpected side status {lhs.status} / {rhs.status}"
        return out

    checks: list[str] = []
    msgs: list[str] = []
    for w, s in (("lhs", lhs), ("rhs", rhs)):
        if s.const is None and not s.closed:
            checks.append("closed")
            msgs.append(f"{w} output is not closed")
        if s.const is None and not s.oriented:
            checks.append("oriented")
            msgs.append(f"{w} output is not consistently oriented")
    if bool(lhs.unbounded) != bool(rhs.unbounded):
        checks.append("unbounded")
        msgs.append(f"unbounded flag differs: lhs {'unbounded' if lhs.unbounded else 'bounded'}"
                    f" ({lhs.label()}), rhs {'unbounded' if rhs.unbounded else 'bounded'} "
                    f"({rhs.label()})")
    if lhs.empty != rhs.empty:
        checks.append("emptiness")
        msgs.append(f"lhs is {lhs.label()}, rhs is {rhs.label()}")
        out["hausdorff"] = out["hausdorff_rel"] = float("inf")
        vol = lhs.volume if not lhs.empty else rhs.volume
        out["volume_rel_diff"] = 1.0 if vol else 0.0
    elif lhs.empty and rhs.empty:
        out["hausdorff"] = out["hausdorff_rel"] = out["volume_rel_diff"] = 0.0
    else:
        if compare is None:
            raise ValueError("judge needs compare for two non-empty sides")
        try:
            d = compare(lhs.mesh, rhs.mesh)
        except RuntimeError as exc:
            out["verdict"] = "error"
            out["reason"] = f"comparison failed: {_short(str(exc))}"
            out["checks_failed"] = checks
            return out
        out.update({k: d.get(k) for k in ("hausdorff", "hausdorff_rel", "volume_rel_diff",
                                          "bbox_diagonal")})
        hr, vr = _num(d.get("hausdorff_rel")), _num(d.get("volume_rel_diff"))
        if hr is None or not hr <= tol:
            checks.append("hausdorff")
            msgs.append(f"symmetric Hausdorff distance {_fmt(_num(d.get('hausdorff')))} = "
                        f"{_fmt(hr)} of the bounding-box diagonal > tol {tol:g}")
        if vr is None or not vr <= tol:
            checks.append("volume")
            msgs.append(f"volumes differ: lhs {d.get('volume'):.12g}, rhs "
                        f"{d.get('volume_ref'):.12g} (relative {_fmt(vr)} > tol {tol:g})")
    checks = list(dict.fromkeys(checks))
    out["checks_failed"] = checks
    if checks:
        out["verdict"] = "fail"
        out["reason"] = "; ".join(msgs)
    else:
        out["verdict"] = "pass"
        out["reason"] = None
    return out


def _short(s: str | None, n: int = 400) -> str:
    s = (s or "").strip().replace("\n", " ")
    return s if len(s) <= n else s[:n - 3] + "..."
