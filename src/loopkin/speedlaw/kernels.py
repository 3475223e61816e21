"""Compiled inner loops of the second-order ``fastest`` law's reachability (numba, cached on disk): the
per-interval feasible polygons and the two sequential passes (the refinement's dense limit check:
:mod:`loopkin.speedlaw.refine_kernel`; the joint path's chain kernels: :mod:`loopkin.speedlaw.chain`).

Each interval's rows α x_i + β x_{i+1} ≤ γ (both sides of every row, :mod:`loopkin.speedlaw.reachability`) cut the
box 0 ≤ x_i, x_{i+1} ≤ :data:`CAP` down to a convex polygon, kept as its edges (the half-planes a x + b y ≤ c that
bound it, in order) and its vertices, each the intersection of two consecutive edges by Cramer's rule from the
rows' own coefficients (not interpolated along an edge, so a far box corner costs no precision). The polygon is
built once per interval and rebuilt only where a refinement round changes that interval's rows; each backward
pass then clips it by K_{i+1} and the node fixes (four half-planes) and reads the controllable set's bounds off
the vertices; the forward pass reads the largest x_{i+1} at the chosen x_i off the edges that face +y.

Exactness: the polygon is the exact projection's domain (a half-plane intersection has no approximation); the
only tolerance is :data:`EPS` (relative) in deciding whether a vertex lies outside a half-plane, which lets a
vertex through that round-off alone puts outside (a sliver of relative width ~1e-11, far inside the solver's own
margin of 2e-9 on every bound).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from loopkin.speedlaw.jit import njit

#: The box the polygons start from: x = ṡ² ≤ CAP [m²/s²] (a tool speed of 10⁶ m/s: no row of a real arm allows it;
#: a node bounded by no row at all reports CAP).
CAP = 1e12
#: A vertex counts as outside a half-plane a x + b y ≤ c when a x + b y − c > EPS (|a x| + |b y| + |c|).
EPS = 1e-11


@njit
def _meet(a1: float, b1: float, c1: float, a2: float, b2: float, c2: float) -> tuple[float, float]:
    """The intersection of the lines a1 x + b1 y = c1 and a2 x + b2 y = c2 (Cramer's rule)."""
    det = a1 * b2 - a2 * b1
    if det == 0.0:  # parallel consecutive edges only bound a degenerate polygon: any point of the first
        return (c1 * a1 / (a1 * a1 + b1 * b1), c1 * b1 / (a1 * a1 + b1 * b1))
    return ((c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det)


@njit
def _clip(
    ea: Any,
    eb: Any,
    ec: Any,
    vx: Any,
    vy: Any,
    n: int,
    a: float,
    b: float,
    c: float,
    ta: Any,
    tb: Any,
    tc: Any,
    tx: Any,
    ty: Any,
) -> int:
    """Cut the polygon of ``n`` edges (``ea``, ``eb``, ``ec``; vertex k = edge k ∩ edge k+1 in ``vx``, ``vy``) by
    a x + b y ≤ c, in place (``t*`` are work arrays); returns the new edge count, 0 if nothing is left."""
    inside = 0
    most, kmax = -np.inf, 0
    for k in range(n):
        ax, by = a * vx[k], b * vy[k]
        out = ax + by - c > EPS * (abs(ax) + abs(by) + abs(c))
        tx[k] = 1.0 if out else 0.0
        inside += 0 if out else 1
        if ax + by - c > most:
            most, kmax = ax + by - c, k
    if inside == n:
        return n
    if inside == 0:
        return 0
    # The run of outside vertices k1..k2 (cyclic) around the most violated one (for a convex polygon the only run;
    # round-off on a sliver could split it, and the worst vertex's run is the one that matters).
    k1 = kmax
    while tx[(k1 - 1) % n] > 0.0:
        k1 = (k1 - 1) % n
    k2 = kmax
    while tx[(k2 + 1) % n] > 0.0:
        k2 = (k2 + 1) % n
    # Kept edges k2+1 … k1 (cyclic), then the new edge; kept vertices k2+1 … k1−1, then the two crossings.
    m = 0
    k = (k2 + 1) % n
    while True:
        ta[m], tb[m], tc[m] = ea[k], eb[k], ec[k]
        if k == k1:
            break
        ty[2 * m], ty[2 * m + 1] = vx[k], vy[k]
        m += 1
        k = (k + 1) % n
    x1, y1 = _meet(ea[k1], eb[k1], ec[k1], a, b, c)
    j = (k2 + 1) % n
    x2, y2 = _meet(a, b, c, ea[j], eb[j], ec[j])
    ty[2 * m], ty[2 * m + 1] = x1, y1
    m += 1
    ta[m], tb[m], tc[m] = a, b, c
    ty[2 * m], ty[2 * m + 1] = x2, y2
    m += 1
    for k in range(m):
        ea[k], eb[k], ec[k] = ta[k], tb[k], tc[k]
        vx[k], vy[k] = ty[2 * k], ty[2 * k + 1]
    return m


@njit
def _bounds(vx: Any, vy: Any, n: int) -> tuple[float, float, float, float]:
    """The polygon's bounding box (x_min, x_max, y_min, y_max): a half-plane that holds its four corners holds
    every vertex (one test instead of one per vertex)."""
    x0, x1, y0, y1 = vx[0], vx[0], vy[0], vy[0]
    for k in range(1, n):
        x0, x1, y0, y1 = min(x0, vx[k]), max(x1, vx[k]), min(y0, vy[k]), max(y1, vy[k])
    return x0, x1, y0, y1


@njit
def _build(
    ha: Any,
    hb: Any,
    hc: Any,
    m: int,
    ea: Any,
    eb: Any,
    ec: Any,
    vx: Any,
    vy: Any,
    ta: Any,
    tb: Any,
    tc: Any,
    tx: Any,
    ty: Any,
) -> int:
    """The polygon x, y ≥ 0, a_k x + b_k y ≤ c_k (k < ``m``: ``ha``, ``hb``, ``hc``) into ``e*``, ``v*``; returns
    its edge count (0: empty), or −1 if it needs more room than ``ea`` has.

    It starts from the box 0 ≤ x ≤ X, 0 ≤ y ≤ Y (counter-clockwise: bottom, right, top, left) that the rows with
    a, b ≥ 0 imply alone (a x ≤ c − b y ≤ c as y ≥ 0), at most :data:`CAP`: a tight box keeps every vertex at the
    scale of the answer, so that a sliver between nearly parallel rows (|α| ≈ |β| ≈ 10⁷ at a short interval) keeps
    its width in floating point. Then each row that some vertex violates (bounding box test first) cuts it."""
    X, Y = CAP, CAP
    for k in range(m):
        a, b, c = ha[k], hb[k], hc[k]
        if a >= 0.0 and b >= 0.0:
            if c < 0.0:
                return 0
            if a > 0.0:
                X = min(X, c / a)
            if b > 0.0:
                Y = min(Y, c / b)
    width = ea.shape[0]
    ea[0], eb[0], ec[0] = 0.0, -1.0, 0.0
    ea[1], eb[1], ec[1] = 1.0, 0.0, X
    ea[2], eb[2], ec[2] = 0.0, 1.0, Y
    ea[3], eb[3], ec[3] = -1.0, 0.0, 0.0
    vx[0], vy[0] = X, 0.0
    vx[1], vy[1] = X, Y
    vx[2], vy[2] = 0.0, Y
    vx[3], vy[3] = 0.0, 0.0
    n = 4
    x0, x1, y0, y1 = 0.0, X, 0.0, Y
    for k in range(m):
        a, b, c = ha[k], hb[k], hc[k]
        if a * (x1 if a > 0.0 else x0) + b * (y1 if b > 0.0 else y0) <= c:
            continue  # holds at every vertex
        if n == width:
            return -1
        n = _clip(ea, eb, ec, vx, vy, n, a, b, c, ta, tb, tc, tx, ty)
        if n == 0:
            return 0
        x0, x1, y0, y1 = _bounds(vx, vy, n)
    return n


@njit
def _both_sides(ha: Any, hb: Any, hc: Any, m: int, a: float, b: float, upper: float, lower: float) -> int:
    """Append the row a x + b y ≤ upper and, negated, −a x − b y ≤ lower (each only where its bound is finite) as
    half-planes at ``m`` of ``ha``, ``hb``, ``hc``; the new count."""
    for sign, g in ((1.0, upper), (-1.0, lower)):
        if np.isfinite(g):
            ha[m], hb[m], hc[m] = sign * a, sign * b, g
            m += 1
    return m


@njit
def polygons(
    alpha: Any, beta: Any, hi: Any, lo: Any, index: Any, PA: Any, PB: Any, PC: Any, PX: Any, PY: Any, PN: Any
) -> int:
    """Build the polygon of each interval ``index[j]`` from its rows j (``alpha``, ``beta``, ``hi``, ``lo`` (J, K);
    an infinite side is no half-plane) into row ``index[j]`` of ``P*`` (edges PA, PB, PC; vertices PX, PY;
    PN the edge count, 0 for an empty polygon). Returns −1, or the j whose polygon outgrew the arrays (the
    intervals before it are built)."""
    width = PA.shape[1]
    ta, tb, tc = np.empty(width), np.empty(width), np.empty(width)
    tx, ty = np.empty(width), np.empty(2 * width)
    ha, hb, hc = np.empty(2 * alpha.shape[1]), np.empty(2 * alpha.shape[1]), np.empty(2 * alpha.shape[1])
    for j in range(index.size):
        m = 0
        for k in range(alpha.shape[1]):
            m = _both_sides(ha, hb, hc, m, alpha[j, k], beta[j, k], hi[j, k], lo[j, k])
        i = index[j]
        n = _build(ha, hb, hc, m, PA[i], PB[i], PC[i], PX[i], PY[i], ta, tb, tc, tx, ty)
        if n < 0:
            return j  # no room for another edge: the caller grows the arrays and calls again
        PN[i] = n
    return -1


@njit
def backward(PA: Any, PB: Any, PC: Any, PX: Any, PY: Any, PN: Any, fix_lo: Any, fix_hi: Any, lo: Any, hi: Any) -> int:
    """The controllable sets K_i = [``lo``_i, ``hi``_i] from the end (K_I = the last node's fix): each interval's
    polygon clipped by K_{i+1} and x_i's fix, its vertices' smallest and largest x. Returns the interval whose set
    is empty (from the end), or −1."""
    n_int, width = PA.shape
    ea, eb, ec = np.empty(width + 4), np.empty(width + 4), np.empty(width + 4)
    vx, vy = np.empty(width + 4), np.empty(width + 4)
    ta, tb, tc = np.empty(width + 4), np.empty(width + 4), np.empty(width + 4)
    tx, ty = np.empty(width + 4), np.empty(2 * width + 8)
    lo[n_int], hi[n_int] = fix_lo[n_int], fix_hi[n_int]
    for i in range(n_int - 1, -1, -1):
        n = PN[i]
        if n == 0:
            return i
        for k in range(n):
            ea[k], eb[k], ec[k], vx[k], vy[k] = PA[i, k], PB[i, k], PC[i, k], PX[i, k], PY[i, k]
        if np.isfinite(hi[i + 1]):
            n = _clip(ea, eb, ec, vx, vy, n, 0.0, 1.0, hi[i + 1], ta, tb, tc, tx, ty)
        if n > 0 and lo[i + 1] > 0.0:
            n = _clip(ea, eb, ec, vx, vy, n, 0.0, -1.0, -lo[i + 1], ta, tb, tc, tx, ty)
        if n > 0 and np.isfinite(fix_hi[i]):
            n = _clip(ea, eb, ec, vx, vy, n, 1.0, 0.0, fix_hi[i], ta, tb, tc, tx, ty)
        if n > 0 and fix_lo[i] > 0.0:
            n = _clip(ea, eb, ec, vx, vy, n, -1.0, 0.0, -fix_lo[i], ta, tb, tc, tx, ty)
        if n == 0:
            return i
        low, high = vx[0], vx[0]
        for k in range(1, n):
            low = min(low, vx[k])
            high = max(high, vx[k])
        lo[i] = max(low, fix_lo[i], 0.0)
        hi[i] = max(min(high, fix_hi[i]), lo[i])
    return -1


@njit
def forward(PA: Any, PB: Any, PC: Any, PN: Any, lo: Any, hi: Any, x: Any) -> None:
    """The greedy pass: x_0 = ``lo``_0, then x_{i+1} the largest value in K_{i+1} that interval i's polygon allows
    at x_i (the edges facing +y: y ≤ (c − a x_i)/b), at least lo_{i+1}."""
    n_int = PA.shape[0]
    x[0] = lo[0]
    for i in range(n_int):
        xi = x[i]
        reach = hi[i + 1]
        for k in range(PN[i]):
            b = PB[i, k]
            if b > 0.0:
                v = (PC[i, k] - PA[i, k] * xi) / b
                if v < reach:
                    reach = v
        x[i + 1] = max(lo[i + 1], reach)


@njit
def polygons_points(
    U0: Any,
    U1: Any,
    X0: Any,
    X1: Any,
    A: Any,
    B: Any,
    C: Any,
    use: Any,
    lo: Any,
    hi: Any,
    index: Any,
    PA: Any,
    PB: Any,
    PC: Any,
    PX: Any,
    PY: Any,
    PN: Any,
) -> int:
    """:func:`polygons` straight from the constraint points: interval ``index[j]`` gets the rows of point p and
    kind r where ``use[j, p, r]`` (A not NaN), α = A u0 + B x0, β = A u1 + B x1, lo − C ≤ α x_i + β x_{i+1} ≤
    hi − C (``U0`` … ``X1`` (J, P) the law's coefficients, ``A``, ``B``, ``C`` (J, P, R), ``lo``, ``hi`` (R,)):
    the same half-planes :func:`~loopkin.speedlaw.reachability.inequalities` packs, without packing them.
    Returns as :func:`polygons` does."""
    width = PA.shape[1]
    ta, tb, tc = np.empty(width), np.empty(width), np.empty(width)
    tx, ty = np.empty(width), np.empty(2 * width)
    size = 2 * A.shape[1] * A.shape[2]
    ha, hb, hc = np.empty(size), np.empty(size), np.empty(size)
    for j in range(index.size):
        m = 0
        for p in range(A.shape[1]):
            for r in range(A.shape[2]):
                ar = A[j, p, r]
                if not use[j, p, r] or np.isnan(ar):
                    continue
                a = ar * U0[j, p] + B[j, p, r] * X0[j, p]
                b = ar * U1[j, p] + B[j, p, r] * X1[j, p]
                m = _both_sides(ha, hb, hc, m, a, b, hi[r] - C[j, p, r], C[j, p, r] - lo[r])
        i = index[j]
        n = _build(ha, hb, hc, m, PA[i], PB[i], PC[i], PX[i], PY[i], ta, tb, tc, tx, ty)
        if n < 0:
            return j  # no room for another edge: the caller grows the arrays and calls again
        PN[i] = n
    return -1
