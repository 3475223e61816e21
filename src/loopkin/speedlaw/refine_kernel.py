"""The second-order ``fastest`` law's refinement check, compiled (numba, cached on disk): one pass over the points of
the intervals that changed, finding the cuts (check points over their bound, which become constraints) and the
probes (where a row's parabola through its worst point peaks between points) of :mod:`loopkin.speedlaw.solver`'s
refinement. The reachability's polygons and passes: :mod:`loopkin.speedlaw.kernels`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from loopkin.speedlaw.jit import njit


@njit
def check(
    active: Any,
    A: Any,
    B: Any,
    C: Any,
    w: Any,
    U0: Any,
    U1: Any,
    X0: Any,
    X1: Any,
    x: Any,
    lo: Any,
    hi: Any,
    scale: Any,
    con: Any,
    done: Any,
    tolerance: float,
    level: float,
    near: float,
    converged: float,
    changed: Any,
    worst_out: Any,
    probe_i: Any,
    probe_w: Any,
    probe_r: Any,
) -> tuple[int, int]:
    """One refinement check of the law ``x`` at every point of the intervals where ``active`` (I,) is true
    (``A``, ``B``, ``C`` (I, P, R) at fractions ``w`` (I, P), NaN for padding; ``U0`` … ``X1`` (I, P) the law's
    coefficients).

    A row's use at a point is (value − hi, lo − value)⁺ / ``scale`` (relative, ≤ 0 within). Cuts: every check
    point (``con`` false) above ``tolerance`` becomes a constraint (``con`` set, ``changed``[i] set). Probes:
    for each (interval, kind) not ``done`` within ``near`` of its bound somewhere, the vertex of the parabola
    through its worst point and the two around it (by w), where the parabola opens down, peaks above ``level``
    and no point is closer than ``converged`` × the stencil's width; written to ``probe_*``.
    ``worst_out`` (I, R): each row's largest use over the interval's points (left as it is where not active).
    Returns (the number of cuts, the
    number of probes)."""
    n_int, n_pt, n_kind = A.shape
    order = np.empty(n_pt, dtype=np.intp)
    u, xs, v = np.empty(n_pt), np.empty(n_pt), np.empty(n_pt)
    cuts, probes = 0, 0
    for i in range(n_int):
        if not active[i]:
            continue
        # The interval's valid points, sorted by w (insertion sort: a handful of points).
        m = 0
        for p in range(n_pt):
            if np.isnan(w[i, p]):
                continue
            k = m
            while k > 0 and w[i, order[k - 1]] > w[i, p]:
                order[k] = order[k - 1]
                k -= 1
            order[k] = p
            m += 1
            u[p] = U0[i, p] * x[i] + U1[i, p] * x[i + 1]
            xs[p] = X0[i, p] * x[i] + X1[i, p] * x[i + 1]
        for r in range(n_kind):
            worst, at = -np.inf, -1
            for q in range(m):
                p = order[q]
                a = A[i, p, r]
                if np.isnan(a):
                    v[q] = -np.inf
                    continue
                value = a * u[p] + B[i, p, r] * xs[p] + C[i, p, r]
                over = max(value - hi[r], lo[r] - value) / scale[r]
                v[q] = over
                if over > worst:
                    worst, at = over, q
                if over > tolerance and not con[i, p, r]:
                    con[i, p, r] = True
                    changed[i] = True
                    cuts += 1
            worst_out[i, r] = worst
            if done[i, r] or not worst > -near or m < 3:
                continue
            j = min(max(at, 1), m - 2)
            w0, w1, w2 = w[i, order[j - 1]], w[i, order[j]], w[i, order[j + 1]]
            v0, v1, v2 = v[j - 1], v[j], v[j + 1]
            denom = (w0 - w1) * (w0 - w2) * (w1 - w2)
            if denom == 0.0 or not (np.isfinite(v0) and np.isfinite(v2)):
                continue
            a2 = (w2 * (v1 - v0) + w1 * (v0 - v2) + w0 * (v2 - v1)) / denom
            b2 = (w2**2 * (v0 - v1) + w1**2 * (v2 - v0) + w0**2 * (v1 - v2)) / denom
            if not a2 < 0.0:
                continue
            vertex = min(max(-b2 / (2.0 * a2), w0), w2)
            peak = v1 + a2 * (vertex - w1) ** 2 + (2.0 * a2 * w1 + b2) * (vertex - w1)
            gap = np.inf
            for q in range(m):
                gap = min(gap, abs(w[i, order[q]] - vertex))
            if peak > level and gap > converged * (w2 - w0) and probes < probe_i.size:
                probe_i[probes], probe_w[probes], probe_r[probes] = i, vertex, r
                probes += 1
    return cuts, probes
