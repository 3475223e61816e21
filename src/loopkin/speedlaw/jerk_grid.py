"""The grid of the jerk-limited ``fastest`` law and its linear structure (:mod:`loopkin.speedlaw.jerk`'s LP).

The law is :class:`~loopkin.speedlaw.smooth.SmoothLaw`: x = ṡ² quadratic on every inner interval, a constant-jerk
ramp x = x_f w^{4/3} on an interval next to a rest node. Its unknowns are z = [x (I + 1), d (I + 1)], the node
values x_i and slopes d_i = dx/ds, and everything the LP needs of them is linear in z:

- :func:`curvature_steps`: where the path's curvature steps (T1 and T2 of a loop without clothoid transitions); q″
  jumps there, so the law comes to rest;
- :func:`jerk_grid`: the nodes, uniform between piece joins, rest nodes and the ends of held stretches, with a short
  ramp interval next to every rest node;
- :func:`point_maps`: the sparse maps from z to x, x′, x″ at the points of every interval;
- :func:`continuity`: the equalities that make x C¹ (inner intervals) and fix the ramps' slope at their far node;
- :func:`duration_gradient`: d(duration)/dz, the cost each LP round minimises (linearised).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.speedlaw.hold import CornerHold
from loopkin.speedlaw.joint_path import PathPlan

#: The ramp next to a rest node spans this fraction of the grid spacing.
REST_REFINE = 0.1
#: A join is a curvature step where |p″| changes by more than this fraction of the path's largest curvature.
STEP_TOLERANCE = 1e-9


def curvature_steps(plan: PathPlan) -> FloatArray:
    """Arc lengths [m] of the joins where p″ steps."""
    path = plan.path
    left, right = [], []
    for k in range(1, len(path.pieces)):
        a, b = path.pieces[k - 1].segment, path.pieces[k].segment
        left.append(a(np.array([a.length]), 2)[0])
        right.append(b(np.array([0.0]), 2)[0])
    if not left:
        return np.zeros(0)
    jump = np.linalg.norm(np.array(left) - np.array(right), axis=1)
    scale = max(float(np.abs(np.concatenate([left, right])).max()), 1e-300)
    return np.asarray(path.starts[1:-1][jump > STEP_TOLERANCE * scale], dtype=float)


def jerk_grid(
    plan: PathPlan, n: int, rests: FloatArray, held: CornerHold | None = None
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp]]:
    """Nodes (I + 1,), piece (I,) and ramp flags (I,): uniform between piece joins, rest nodes and the ends of held
    stretches, with one more node :data:`REST_REFINE` of the spacing away from every rest node (the ramp interval)."""
    starts = plan.path.starts
    length = float(starts[-1])
    extra = [v for st in (held.stretches if held else ()) for v in st]
    breaks = np.unique(np.concatenate([starts, rests, extra, [0.0, length]]))
    rest_set = np.unique(np.concatenate([[0.0, length], rests]))
    nodes: list[float] = [0.0]
    for lo, hi in itertools.pairwise(breaks):
        if hi - lo <= 1e-12 * length:
            continue
        count = max(3, math.ceil(n * (hi - lo) / length))
        inner = list(np.linspace(lo, hi, count + 1)[1:])
        h = (hi - lo) / count
        if np.any(np.isclose(rest_set, lo, atol=1e-12)):
            inner = [lo + h * REST_REFINE, *inner]
        if np.any(np.isclose(rest_set, hi, atol=1e-12)):
            inner = [*inner[:-1], hi - h * REST_REFINE, hi]
        nodes += inner
    s = np.array(nodes)
    s[-1] = length
    mid = 0.5 * (s[:-1] + s[1:])
    piece = np.clip(np.searchsorted(starts, mid, side="right") - 1, 0, len(plan.path.pieces) - 1)
    at_rest = np.isin(np.round(s, 12), np.round(rest_set, 12))
    ramp = np.zeros(s.size - 1, dtype=np.intp)
    ramp[at_rest[:-1]] = 1
    ramp[at_rest[1:]] = -1
    return s, piece, ramp


def point_maps(s: FloatArray, ramp: NDArray[np.intp], w: FloatArray) -> dict[str, sp.csr_matrix]:
    """Sparse maps (I·P, 2 (I+1)) from z = [x (I+1), d (I+1)] to x (``"x"``), x′ = 2 s̈ (``"dx"``) and x″
    (``"ddx"``) at the points of every interval, at fractions ``w`` (P,) of it."""
    n = s.size - 1
    m = n + 1
    delta = np.diff(s)
    P = w.size
    rows_x, rows_dx, rows_ddx = [], [], []
    for i in range(n):
        d = delta[i]
        for p, wp in enumerate(w):
            r = i * P + p
            tau = wp * d
            if ramp[i] > 0:  # x = x_{i+1} w^{4/3}, x′ = (4/3) x_{i+1} w^{1/3}/Δ
                rows_x.append((r, i + 1, wp ** (4 / 3)))
                rows_dx.append((r, i + 1, (4 / 3) * np.cbrt(wp) / d))
            elif ramp[i] < 0:
                wl = 1.0 - wp
                rows_x.append((r, i, wl ** (4 / 3)))
                rows_dx.append((r, i, -(4 / 3) * np.cbrt(wl) / d))
            else:
                rows_x += [(r, i, 1.0), (r, m + i, tau - tau**2 / (2 * d)), (r, m + i + 1, tau**2 / (2 * d))]
                rows_dx += [(r, m + i, 1.0 - wp), (r, m + i + 1, wp)]
                rows_ddx += [(r, m + i, -1.0 / d), (r, m + i + 1, 1.0 / d)]

    def build(entries: list[tuple[int, int, float]]) -> sp.csr_matrix:
        if not entries:
            return sp.csr_matrix((n * P, 2 * m))
        r, c, v = zip(*entries, strict=True)
        return sp.csr_matrix((v, (r, c)), shape=(n * P, 2 * m))

    return {"x": build(rows_x), "dx": build(rows_dx), "ddx": build(rows_ddx)}


def continuity(s: FloatArray, ramp: NDArray[np.intp]) -> tuple[sp.csr_matrix, FloatArray]:
    """The equalities A z = b (one row per interval): inner intervals x_{i+1} − x_i − (d_i + d_{i+1}) Δ/2 = 0;
    ramps: the slope at the far node, d_f = ±(4/3) x_f/Δ."""
    n, m = s.size - 1, s.size
    delta = np.diff(s)
    eq_r, eq_c, eq_v = [], [], []
    row = 0
    for i in range(n):
        if ramp[i] == 0:
            eq_r += [row] * 4
            eq_c += [i + 1, i, m + i, m + i + 1]
            eq_v += [1.0, -1.0, -delta[i] / 2, -delta[i] / 2]
        elif ramp[i] > 0:
            eq_r += [row, row]
            eq_c += [m + i + 1, i + 1]
            eq_v += [1.0, -(4 / 3) / delta[i]]
        else:
            eq_r += [row, row]
            eq_c += [m + i, i]
            eq_v += [1.0, (4 / 3) / delta[i]]
        row += 1
    return sp.csr_matrix((eq_v, (eq_r, eq_c)), shape=(row, 2 * m)), np.zeros(row)


def duration_gradient(
    s: FloatArray, ramp: NDArray[np.intp], z: FloatArray, m: int, X: sp.csr_matrix, w: FloatArray
) -> FloatArray:
    """d(duration)/dz at z: Simpson's rule on inner intervals, 3Δ/√x_f on ramps."""
    delta = np.diff(s)
    P = w.size
    x = np.maximum(X @ z, 1e-12)
    weights = np.tile([1.0, 4.0, 1.0], delta.size) * np.repeat(delta / 6.0, P)
    weights[np.repeat(ramp != 0, P)] = 0.0
    g_pts = -0.5 * weights * x**-1.5
    grad = X.T @ g_pts
    xn = np.maximum(z[:m], 1e-12)
    for i in np.flatnonzero(ramp > 0):
        grad[i + 1] += -1.5 * delta[i] * xn[i + 1] ** -1.5
    for i in np.flatnonzero(ramp < 0):
        grad[i] += -1.5 * delta[i] * xn[i] ** -1.5
    return np.asarray(grad)
