"""Closed, oriented meshes that intersect themselves: the inputs whose solid is defined by the
winding number (the set where it is at least 1; evaluator/README.md "Winding numbers").

* :func:`squeezed_torus` -- a torus around an ellipse narrower than the tube: the tube's two
  long sides overlap across the hole (winding number 2 there), one connected surface;
* :func:`tube` along a closed curve -- :func:`figure_eight` (a planar loop crossing itself:
  the two passes of the tube overlap at the crossing, winding number 2 there) and
  :func:`double_loop` (a curve going twice around an axis at nearby radii: the tube folds
  over itself, winding number 2 along most of its length);
* :func:`overlapping_components` -- closed components concatenated into one mesh where they
  overlap (winding number 2 or 3 where they do).

Every mesh is checked closed and oriented with positive signed volume (faces reversed if
needed); the vertices come from trigonometric samples, so no two faces are exactly coplanar
by construction.
"""
from __future__ import annotations

import numpy as np

__all__ = ["squeezed_torus", "ellipse", "tube", "figure_eight", "double_loop", "overlapping_components"]


def _outward(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """F with positive signed volume (the integral of the winding number)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    vol = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0
    return F if vol > 0 else np.ascontiguousarray(F[:, ::-1])


def ellipse(samples: int = 32, a: float = 1.0, b: float = 0.3) -> np.ndarray:
    """An ellipse in the plane z = 0, semi-axes ``a`` (x) and ``b`` (y), slightly tilted so no
    two of its samples are mirror images across a coordinate plane."""
    t = 2 * np.pi * (np.arange(samples) + 0.29) / samples
    return np.stack([a * np.cos(t), b * np.sin(t), 0.03 * a * np.cos(t + 0.7)], -1)


def squeezed_torus(a: float = 1.0, b: float = 0.3, r: float = 0.45, major: int = 32,
                   minor: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A torus around an ellipse whose short semi-axis ``b`` is less than the tube radius
    ``r``: the two long sides of the tube overlap across the hole (winding number 2 there),
    one connected, closed, oriented surface."""
    if not (0 < b < r < a):
        raise ValueError(f"squeezed_torus: need 0 < b < r < a, got a={a}, b={b}, r={r}")
    return tube(ellipse(major, a, b), r, minor)


def _grid_faces(V: np.ndarray, n: int, m: int) -> np.ndarray:
    """Two triangles per quad of an n x m periodic grid of vertices (row-major)."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = i * m + j
    b = ((i + 1) % n) * m + j
    c = ((i + 1) % n) * m + (j + 1) % m
    d = i * m + (j + 1) % m
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                        np.stack([a, c, d], -1).reshape(-1, 3)]).astype(np.int64)
    return _outward(V, F)


def tube(curve: np.ndarray, radius: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A closed tube of circular section around the closed polyline ``curve`` (n x 3, the
    last point joined to the first). The section's frame is the curve's tangent with the
    direction closest to z (the curves here never run along z)."""
    c = np.asarray(curve, dtype=np.float64)
    n = len(c)
    T = np.roll(c, -1, axis=0) - np.roll(c, 1, axis=0)
    T /= np.linalg.norm(T, axis=1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    N = up - np.outer(T @ up, np.ones(3)) * T
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    B = np.cross(T, N)
    a = 2 * np.pi * (np.arange(sides) + 0.25) / sides
    V = (c[:, None, :] + radius * (np.cos(a)[None, :, None] * N[:, None, :]
                                   + np.sin(a)[None, :, None] * B[:, None, :])).reshape(-1, 3)
    return V, _grid_faces(V, n, sides)


def figure_eight(samples: int = 48, size: float = 1.0) -> np.ndarray:
    """A lemniscate-like closed curve in the plane z = 0 crossing itself once at the origin,
    lifted a little in z away from the crossing so its tube is not symmetric."""
    t = 2 * np.pi * (np.arange(samples) + 0.37) / samples
    return np.stack([size * np.sin(t), size * np.sin(t) * np.cos(t),
                     0.05 * size * np.cos(t)], -1)


def double_loop(samples: int = 64, radius: float = 0.8, spread: float = 0.12) -> np.ndarray:
    """A closed curve going twice around the z axis, its radius oscillating by ``spread``
    (the two turns at nearly the same radius: a tube along it overlaps itself)."""
    t = 4 * np.pi * (np.arange(samples) + 0.41) / samples
    rho = radius + spread * np.cos(t / 2)
    return np.stack([rho * np.cos(t), rho * np.sin(t), 0.1 * np.sin(t / 2)], -1)


def overlapping_components(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Closed meshes concatenated into one mesh (their overlaps are not resolved)."""
    Vs, Fs, off = [], [], 0
    for V, F in parts:
        Vs.append(np.asarray(V, dtype=np.float64))
        Fs.append(np.asarray(F, dtype=np.int64) + off)
        off += len(V)
    return np.ascontiguousarray(np.concatenate(Vs)), np.ascontiguousarray(np.concatenate(Fs))
