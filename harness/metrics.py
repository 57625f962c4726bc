"""How far a result is from a reference: the one definition of every relative figure.

Every sweep compares two meshes with :func:`compare` (or :func:`compare_files`, its worker
call on saved meshes): the benchmark an output with its case's reference, the identity sweep
the two sides of a law, the random trees an evaluator's output with the oracle's. The
definitions (also in :data:`csgbench.harness.records.METRICS`):

* ``hausdorff``: the symmetric Hausdorff distance of the two surfaces, sampled in double
  precision (:func:`csgbench.harness.hausdorff.hausdorff`); 0 without sampling when both hold the
  same oriented triangles bit for bit (``identical``), infinite when one is empty and the
  other not.
* ``bbox_diagonal``: the diagonal of the bounding box of both meshes' used vertices together
  (so the figure is symmetric, and a result far from the reference is not measured against
  the reference's box alone).
* ``hausdorff_rel = hausdorff / bbox_diagonal`` (0 for two empty meshes).
* ``volume_rounding``: how far the rounding of both meshes can move their signed volumes
  apart, the sum of :func:`csgbench.harness.mesh.volume_rounding` of each (the volume a move
  of every vertex by its rounding sweeps, plus the floating-point error of the volume's sum).
* ``volume_rel_diff = max(0, |v - v_ref| - volume_rounding) / max(|v|, |v_ref|)`` of the
  signed volumes (symmetric, at most 2; 0 when both volumes are 0): the difference the
  output's rounding cannot explain. (Two exact evaluators' slivers -- volumes of 1e-17 between
  nearly coplanar faces -- differ by their whole volume once rounded.)

A mesh is ``(V, F, unbounded)`` or anything with those attributes
(:class:`csgbench.harness.evaluator.Result`).
"""
from __future__ import annotations

import numpy as np

from .exact_match import same_triangles
from .hausdorff import hausdorff
from .mesh import bbox_diagonal, signed_volume, volume_rounding
from .treeio import load_mesh

__all__ = ["compare", "compare_files", "relative", "DEFAULT_SAMPLES"]

#: face samples per mesh of the Hausdorff distance (the benchmark's; the sweeps that compare
#: thousands of small meshes pass fewer, ``--samples``)
DEFAULT_SAMPLES = 20000


def _parts(mesh) -> tuple[np.ndarray, np.ndarray, bool]:
    if isinstance(mesh, tuple):
        V, F, unbounded = mesh
    else:
        V, F, unbounded = mesh.V, mesh.F, mesh.unbounded
    return (np.asarray(V, dtype=np.float64).reshape(-1, 3),
            np.asarray(F, dtype=np.int64).reshape(-1, 3), bool(unbounded))


def relative(value: float, scale: float) -> float:
    """``value / scale``; 0 / 0 is 0 and x / 0 infinite."""
    if scale > 0:
        return value / scale
    return 0.0 if value == 0 else float("inf")


def compare(result, reference, samples: int = DEFAULT_SAMPLES) -> dict:
    """The distances of ``result`` to ``reference`` (see the module's definitions).

    Returns ``hausdorff``, ``bbox_diagonal``, ``hausdorff_rel``, ``volume``, ``volume_ref``,
    ``volume_rounding``, ``volume_rel_diff``, ``identical``, ``unbounded``, ``unbounded_ref``.
    """
    V, F, ub = _parts(result)
    VR, FR, ubr = _parts(reference)
    identical = (V.shape == VR.shape and F.shape == FR.shape and np.array_equal(V, VR)
                 and np.array_equal(F, FR))
    if not identical and len(F) == len(FR):
        # the same oriented triangles in any order and numbering: the same surface exactly
        identical = same_triangles(V, F, VR, FR)[0]
    used = [W[np.unique(G)] for W, G in ((V, F), (VR, FR)) if len(G)]
    diag = bbox_diagonal(np.concatenate(used)) if used else 0.0
    d = 0.0 if identical else hausdorff(V, F, VR, FR, n_face_samples=int(samples))
    vol, vol_ref = signed_volume(V, F), signed_volume(VR, FR)
    rounding = volume_rounding(V, F) + volume_rounding(VR, FR)
    return {"hausdorff": float(d), "bbox_diagonal": float(diag),
            "hausdorff_rel": float(relative(d, diag)), "volume": float(vol),
            "volume_ref": float(vol_ref),
            "volume_rounding": float(rounding),
            "volume_rel_diff": float(relative(max(0.0, abs(vol - vol_ref) - rounding),
                                              max(abs(vol), abs(vol_ref)))),
            "identical": bool(identical), "unbounded": ub, "unbounded_ref": ubr}


def compare_files(mesh: str, reference_mesh: str, samples: int = DEFAULT_SAMPLES) -> dict:
    """:func:`compare` of two saved meshes (:func:`csgbench.harness.treeio.save_mesh` files); run in a
    worker of its own, since distance code can crash or hang like any other."""
    return compare(load_mesh(mesh), load_mesh(reference_mesh), samples)
