"""Compiled inner loops of the second-order ``fastest`` law (numba, cached on disk): the per-interval feasible
polygons of the reachability analysis, its two sequential passes, and the dense limit check of the refinement;
and, for the joint path (:mod:`loopkin.speedlaw.joint_path`), a serial chain's tool Jacobians, J̇ q̇ and RNEA
(:func:`chain_jacobians`, :func:`chain_drifts`, :func:`chain_rnea`).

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

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

_F = TypeVar("_F", bound=Callable[..., Any])
#: numba's decorator, typed as the identity (numba ships no type information).
njit = cast(Callable[[_F], _F], numba.njit(cache=True, nogil=True, error_model="numpy"))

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
def _clip(ea: Any, eb: Any, ec: Any, vx: Any, vy: Any, n: int, a: float, b: float, c: float,
          ta: Any, tb: Any, tc: Any, tx: Any, ty: Any) -> int:  # fmt: skip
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
def _build(ha: Any, hb: Any, hc: Any, m: int, ea: Any, eb: Any, ec: Any, vx: Any, vy: Any, ta: Any, tb: Any,
           tc: Any, tx: Any, ty: Any) -> int:  # fmt: skip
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
def polygons(alpha: Any, beta: Any, hi: Any, lo: Any, index: Any, PA: Any, PB: Any, PC: Any, PX: Any, PY: Any,
             PN: Any) -> int:  # fmt: skip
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
            a, b = alpha[j, k], beta[j, k]
            for sign, g in ((1.0, hi[j, k]), (-1.0, lo[j, k])):
                if np.isfinite(g):
                    ha[m], hb[m], hc[m] = sign * a, sign * b, g
                    m += 1
        i = index[j]
        n = _build(ha, hb, hc, m, PA[i], PB[i], PC[i], PX[i], PY[i], ta, tb, tc, tx, ty)
        if n < 0:
            return j  # no room for another edge: the caller grows the arrays and calls again
        PN[i] = n
    return -1


@njit
def backward(PA: Any, PB: Any, PC: Any, PX: Any, PY: Any, PN: Any, fix_lo: Any, fix_hi: Any, lo: Any,
             hi: Any) -> int:  # fmt: skip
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
def polygons_points(U0: Any, U1: Any, X0: Any, X1: Any, A: Any, B: Any, C: Any, use: Any, lo: Any, hi: Any,
                    index: Any, PA: Any, PB: Any, PC: Any, PX: Any, PY: Any, PN: Any) -> int:  # fmt: skip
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
                for sign, g in ((1.0, hi[r] - C[j, p, r]), (-1.0, C[j, p, r] - lo[r])):
                    if np.isfinite(g):
                        ha[m], hb[m], hc[m] = sign * a, sign * b, g
                        m += 1
        i = index[j]
        n = _build(ha, hb, hc, m, PA[i], PB[i], PC[i], PX[i], PY[i], ta, tb, tc, tx, ty)
        if n < 0:
            return j  # no room for another edge: the caller grows the arrays and calls again
        PN[i] = n
    return -1


@njit
def check(active: Any, A: Any, B: Any, C: Any, w: Any, U0: Any, U1: Any, X0: Any, X1: Any, x: Any, lo: Any, hi: Any,
          scale: Any, con: Any, done: Any, tolerance: float, level: float, near: float, converged: float, changed: Any,
          worst_out: Any, probe_i: Any, probe_w: Any, probe_r: Any) -> tuple[int, int]:  # fmt: skip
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


@njit
def _rotation(kind: int, ux: float, uy: float, uz: float, q: float, out: Any) -> None:
    """The joint's own rotation into ``out`` (3, 3): about the unit axis u by q (Rodrigues) for a revolute joint
    (``kind`` 0), the identity for a prismatic one."""
    if kind != 0:
        for r in range(3):
            for k in range(3):
                out[r, k] = 1.0 if r == k else 0.0
        return
    c, s = np.cos(q), np.sin(q)
    t = 1.0 - c
    out[0, 0], out[0, 1], out[0, 2] = c + ux * ux * t, ux * uy * t - uz * s, ux * uz * t + uy * s
    out[1, 0], out[1, 1], out[1, 2] = uy * ux * t + uz * s, c + uy * uy * t, uy * uz * t - ux * s
    out[2, 0], out[2, 1], out[2, 2] = uz * ux * t - uy * s, uz * uy * t + ux * s, c + uz * uz * t


@njit
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@njit
def chain_rnea(q: Any, dq: Any, ddq: Any, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, mass: Any, com: Any,
               inertia: Any, armature: Any, gravity: Any, g_out: Any, a_out: Any, b_out: Any) -> None:  # fmt: skip
    """The effort coefficients of a serial chain of one-coordinate joints at N samples, one pass per sample:
    ``g_out`` = RNEA(q, 0, 0) (gravity), ``a_out`` = RNEA(q, 0, q′) − g = M q′ and ``b_out`` = RNEA(q, q′, q″) − g
    (all (N, nv)).

    Pinocchio's recursive Newton–Euler algorithm in the joints' local frames (the recursion and frames of
    ``pin.rnea``; the sums run in another order, so equal to round-off): joint j ≥ 1 (coordinate j − 1) has parent
    ``parent[j]`` (0: the base), ``kind[j]`` 0 revolute about / 1 prismatic along the unit ``axis[j]`` (3,), its
    placement (``Rp[j]`` (3, 3), ``pp[j]`` (3,)) in the parent's frame; its body has ``mass[j]``, centre of mass
    ``com[j]`` (3,) and rotational inertia about it ``inertia[j]`` (3, 3) in the joint's frame; ``armature`` (nv,)
    times q̈ is added as Pinocchio does; ``gravity`` (3,) is the model's (the base accelerates by −g). The three
    share the kinematics and are carried as separate linear parts: gravity alone, q′ as acceleration at rest
    without gravity (M q′), the full motion without gravity — so a and b need no subtraction of g.
    """
    nj = parent.size
    R = np.empty((nj, 3, 3))  # rotation of joint j's frame in its parent's
    P = np.empty((nj, 3))  # origin of joint j's frame in its parent's
    Rj = np.empty((3, 3))
    M = np.zeros((4, nj, 6))  # (linear, angular) motions: velocity; accelerations from g, from q′, of the motion
    F = np.zeros((3, nj, 6))  # (linear, angular) forces of the three accelerations
    n = q.shape[0]
    for i in range(n):
        for j in range(1, nj):
            k = j - 1
            ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
            _rotation(kind[j], ux, uy, uz, q[i, k], Rj)
            for r in range(3):
                for c in range(3):
                    R[j, r, c] = Rp[j, r, 0] * Rj[0, c] + Rp[j, r, 1] * Rj[1, c] + Rp[j, r, 2] * Rj[2, c]
                P[j, r] = pp[j, r]
                if kind[j] != 0:
                    P[j, r] += (Rp[j, r, 0] * ux + Rp[j, r, 1] * uy + Rp[j, r, 2] * uz) * q[i, k]
            # the parent's motions in this frame: linear' = Rᵀ (linear − p × angular), angular' = Rᵀ angular
            lam = parent[j]
            for m in range(4):
                if lam == 0:
                    w0, w1, w2 = 0.0, 0.0, 0.0
                    l0, l1, l2 = (-gravity[0], -gravity[1], -gravity[2]) if m == 1 else (0.0, 0.0, 0.0)
                else:
                    l0, l1, l2 = M[m, lam, 0], M[m, lam, 1], M[m, lam, 2]
                    w0, w1, w2 = M[m, lam, 3], M[m, lam, 4], M[m, lam, 5]
                c0, c1, c2 = _cross(P[j, 0], P[j, 1], P[j, 2], w0, w1, w2)
                l0, l1, l2 = l0 - c0, l1 - c1, l2 - c2
                for r in range(3):
                    M[m, j, r] = R[j, 0, r] * l0 + R[j, 1, r] * l1 + R[j, 2, r] * l2
                    M[m, j, 3 + r] = R[j, 0, r] * w0 + R[j, 1, r] * w1 + R[j, 2, r] * w2
            # the joint's own terms: S q̇ in the velocity, S q′ at rest, S q″ + v × S q̇ in the motion's acceleration
            off = 3 if kind[j] == 0 else 0  # S = (0, u) revolute, (u, 0) prismatic
            v, w = dq[i, k], ddq[i, k]
            s0, s1, s2 = ux * v, uy * v, uz * v
            M[0, j, off] += s0
            M[0, j, off + 1] += s1
            M[0, j, off + 2] += s2
            M[2, j, off] += s0
            M[2, j, off + 1] += s1
            M[2, j, off + 2] += s2
            # v × (m_lin, m_ang) = (ω × m_lin + v_lin × m_ang, ω × m_ang) with m = S q̇
            vl0, vl1, vl2 = M[0, j, 0], M[0, j, 1], M[0, j, 2]
            vw0, vw1, vw2 = M[0, j, 3], M[0, j, 4], M[0, j, 5]
            t0, t1, t2 = _cross(vw0, vw1, vw2, s0, s1, s2)
            if off == 3:
                r0, r1, r2 = _cross(vl0, vl1, vl2, s0, s1, s2)
                M[3, j, 0] += r0
                M[3, j, 1] += r1
                M[3, j, 2] += r2
                M[3, j, 3] += t0 + ux * w
                M[3, j, 4] += t1 + uy * w
                M[3, j, 5] += t2 + uz * w
            else:
                M[3, j, 0] += t0 + ux * w
                M[3, j, 1] += t1 + uy * w
                M[3, j, 2] += t2 + uz * w
            # f = I a: I (l, ω) = (m (l − c × ω), I_c ω + c × f_lin)
            mj = mass[j]
            g0, g1, g2 = com[j, 0], com[j, 1], com[j, 2]
            for m in range(4):
                e0, e1, e2 = _cross(g0, g1, g2, M[m, j, 3], M[m, j, 4], M[m, j, 5])
                f0, f1, f2 = mj * (M[m, j, 0] - e0), mj * (M[m, j, 1] - e1), mj * (M[m, j, 2] - e2)
                h0, h1, h2 = _cross(g0, g1, g2, f0, f1, f2)
                o0, o1, o2 = M[m, j, 3], M[m, j, 4], M[m, j, 5]
                n0 = inertia[j, 0, 0] * o0 + inertia[j, 0, 1] * o1 + inertia[j, 0, 2] * o2 + h0
                n1 = inertia[j, 1, 0] * o0 + inertia[j, 1, 1] * o1 + inertia[j, 1, 2] * o2 + h1
                n2 = inertia[j, 2, 0] * o0 + inertia[j, 2, 1] * o1 + inertia[j, 2, 2] * o2 + h2
                if m == 0:  # the motion's bias v ×* I v = (ω × f, ω × n + v_lin × f), kept for row 3
                    c0, c1, c2 = _cross(vw0, vw1, vw2, f0, f1, f2)
                    d0, d1, d2 = _cross(vw0, vw1, vw2, n0, n1, n2)
                    e0, e1, e2 = _cross(vl0, vl1, vl2, f0, f1, f2)
                    b0, b1, b2, b3, b4, b5 = c0, c1, c2, d0 + e0, d1 + e1, d2 + e2
                    continue
                F[m - 1, j, 0], F[m - 1, j, 1], F[m - 1, j, 2] = f0, f1, f2
                F[m - 1, j, 3], F[m - 1, j, 4], F[m - 1, j, 5] = n0, n1, n2
            F[2, j, 0] += b0
            F[2, j, 1] += b1
            F[2, j, 2] += b2
            F[2, j, 3] += b3
            F[2, j, 4] += b4
            F[2, j, 5] += b5
        # backward: τ = Sᵀ f; the parent's f += the placement's action (R f_lin, R f_ang + p × R f_lin)
        for j in range(nj - 1, 0, -1):
            k = j - 1
            off = 3 if kind[j] == 0 else 0
            ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
            g_out[i, k] = ux * F[0, j, off] + uy * F[0, j, off + 1] + uz * F[0, j, off + 2]
            a_out[i, k] = ux * F[1, j, off] + uy * F[1, j, off + 1] + uz * F[1, j, off + 2] + armature[k] * dq[i, k]
            b_out[i, k] = ux * F[2, j, off] + uy * F[2, j, off + 1] + uz * F[2, j, off + 2] + armature[k] * ddq[i, k]
            lam = parent[j]
            if lam == 0:
                continue
            for m in range(3):
                l0 = R[j, 0, 0] * F[m, j, 0] + R[j, 0, 1] * F[m, j, 1] + R[j, 0, 2] * F[m, j, 2]
                l1 = R[j, 1, 0] * F[m, j, 0] + R[j, 1, 1] * F[m, j, 1] + R[j, 1, 2] * F[m, j, 2]
                l2 = R[j, 2, 0] * F[m, j, 0] + R[j, 2, 1] * F[m, j, 1] + R[j, 2, 2] * F[m, j, 2]
                a0 = R[j, 0, 0] * F[m, j, 3] + R[j, 0, 1] * F[m, j, 4] + R[j, 0, 2] * F[m, j, 5]
                a1 = R[j, 1, 0] * F[m, j, 3] + R[j, 1, 1] * F[m, j, 4] + R[j, 1, 2] * F[m, j, 5]
                a2 = R[j, 2, 0] * F[m, j, 3] + R[j, 2, 1] * F[m, j, 4] + R[j, 2, 2] * F[m, j, 5]
                c0, c1, c2 = _cross(P[j, 0], P[j, 1], P[j, 2], l0, l1, l2)
                F[m, lam, 0] += l0
                F[m, lam, 1] += l1
                F[m, lam, 2] += l2
                F[m, lam, 3] += a0 + c0
                F[m, lam, 4] += a1 + c1
                F[m, lam, 5] += a2 + c2


@njit
def _placements(q: Any, i: int, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, oR: Any, o: Any, z: Any,
                Rj: Any, PR: Any) -> None:  # fmt: skip
    """Sample ``i``'s joint frames in the world: rotations ``oR`` (nj, 3, 3), origins ``o`` (nj, 3) and joint axes
    ``z`` (nj, 3) in world axes (frame 0, the base, is the identity at the origin); ``Rj``, ``PR`` (3, 3) work."""
    for r in range(3):
        for c in range(3):
            oR[0, r, c] = 1.0 if r == c else 0.0
        o[0, r] = 0.0
    for j in range(1, parent.size):
        lam, k = parent[j], j - 1
        ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
        _rotation(kind[j], ux, uy, uz, q[i, k], Rj)
        for r in range(3):  # PR = oR_λ Rp_j
            for c in range(3):
                PR[r, c] = oR[lam, r, 0] * Rp[j, 0, c] + oR[lam, r, 1] * Rp[j, 1, c] + oR[lam, r, 2] * Rp[j, 2, c]
        for r in range(3):
            o[j, r] = o[lam, r] + oR[lam, r, 0] * pp[j, 0] + oR[lam, r, 1] * pp[j, 1] + oR[lam, r, 2] * pp[j, 2]
            if kind[j] != 0:  # the slide u q along the placed axis
                o[j, r] += (PR[r, 0] * ux + PR[r, 1] * uy + PR[r, 2] * uz) * q[i, k]
            for c in range(3):
                oR[j, r, c] = PR[r, 0] * Rj[0, c] + PR[r, 1] * Rj[1, c] + PR[r, 2] * Rj[2, c]
            z[j, r] = oR[j, r, 0] * ux + oR[j, r, 1] * uy + oR[j, r, 2] * uz


@njit
def _tool(oR: Any, o: Any, joint: int, tool_p: Any) -> tuple[float, float, float]:
    """The tool frame's origin in the world: joint ``joint``'s frame plus the frame's placement ``tool_p`` (3,)."""
    p0, p1, p2 = tool_p[0], tool_p[1], tool_p[2]
    return (o[joint, 0] + oR[joint, 0, 0] * p0 + oR[joint, 0, 1] * p1 + oR[joint, 0, 2] * p2,
            o[joint, 1] + oR[joint, 1, 0] * p0 + oR[joint, 1, 1] * p1 + oR[joint, 1, 2] * p2,
            o[joint, 2] + oR[joint, 2, 0] * p0 + oR[joint, 2, 1] * p1 + oR[joint, 2, 2] * p2)  # fmt: skip


@njit
def chain_jacobians(q: Any, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, joint: int, tool_p: Any,
                    support: Any, out: Any) -> None:  # fmt: skip
    """``out`` (N, 6, nv): the tool frame's Jacobian [v; ω] in world axes at its origin (Pinocchio's
    LOCAL_WORLD_ALIGNED) at each q (N, nq) of the chain of :func:`chain_rnea`; the frame is fixed to joint
    ``joint`` at ``tool_p`` (3,) in its frame; ``support[j]`` whether joint j moves it (an ancestor or itself).
    Column of joint j: (z_j × (p − o_j), z_j) revolute, (z_j, 0) prismatic; zero where it does not move the tool."""
    nj = parent.size
    oR, o, z = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 3))
    Rj, PR = np.empty((3, 3)), np.empty((3, 3))
    out[:] = 0.0
    for i in range(q.shape[0]):
        _placements(q, i, parent, kind, axis, Rp, pp, oR, o, z, Rj, PR)
        t0, t1, t2 = _tool(oR, o, joint, tool_p)
        for j in range(1, nj):
            if not support[j]:
                continue
            k = j - 1
            if kind[j] == 0:
                c0, c1, c2 = _cross(z[j, 0], z[j, 1], z[j, 2], t0 - o[j, 0], t1 - o[j, 1], t2 - o[j, 2])
                out[i, 0, k], out[i, 1, k], out[i, 2, k] = c0, c1, c2
                out[i, 3, k], out[i, 4, k], out[i, 5, k] = z[j, 0], z[j, 1], z[j, 2]
            else:
                out[i, 0, k], out[i, 1, k], out[i, 2, k] = z[j, 0], z[j, 1], z[j, 2]


@njit
def chain_drifts(q: Any, dq: Any, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, joint: int, tool_p: Any,
                 out: Any) -> None:  # fmt: skip
    """``out`` (N, 6): J̇ q̇ of :func:`chain_jacobians`' Jacobian, the tool origin's classical linear and the
    frame's angular acceleration (world axes) at (q, q̇) with q̈ = 0, by the forward recursion over the joint frames
    (origin o_j and its classical acceleration a_j, angular ω_j and α_j; r = o_j − o_λ): revolute
    ω_j = ω_λ + z_j q̇_j, α_j = α_λ + ω_λ × z_j q̇_j, a_j = a_λ + α_λ × r + ω_λ × (ω_λ × r); prismatic ω_j = ω_λ,
    α_j = α_λ, a_j = a_λ + α_λ × r + ω_λ × (ω_λ × r) + 2 ω_λ × z_j q̇_j; then the tool point, fixed to joint
    ``joint``'s frame, as a point of that body."""
    nj = parent.size
    oR, o, z = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 3))
    Rj, PR = np.empty((3, 3)), np.empty((3, 3))
    w, a, al = np.zeros((nj, 3)), np.zeros((nj, 3)), np.zeros((nj, 3))
    for i in range(q.shape[0]):
        _placements(q, i, parent, kind, axis, Rp, pp, oR, o, z, Rj, PR)
        for j in range(1, nj):
            lam, qd = parent[j], dq[i, j - 1]
            r0, r1, r2 = o[j, 0] - o[lam, 0], o[j, 1] - o[lam, 1], o[j, 2] - o[lam, 2]
            w0, w1, w2 = w[lam, 0], w[lam, 1], w[lam, 2]
            c0, c1, c2 = _cross(w0, w1, w2, r0, r1, r2)
            d0, d1, d2 = _cross(al[lam, 0], al[lam, 1], al[lam, 2], r0, r1, r2)
            e0, e1, e2 = _cross(w0, w1, w2, c0, c1, c2)
            s0, s1, s2 = z[j, 0] * qd, z[j, 1] * qd, z[j, 2] * qd
            f0, f1, f2 = _cross(w0, w1, w2, s0, s1, s2)
            a[j, 0], a[j, 1], a[j, 2] = a[lam, 0] + d0 + e0, a[lam, 1] + d1 + e1, a[lam, 2] + d2 + e2
            if kind[j] == 0:
                w[j, 0], w[j, 1], w[j, 2] = w0 + s0, w1 + s1, w2 + s2
                al[j, 0], al[j, 1], al[j, 2] = al[lam, 0] + f0, al[lam, 1] + f1, al[lam, 2] + f2
            else:
                w[j, 0], w[j, 1], w[j, 2] = w0, w1, w2
                al[j, 0], al[j, 1], al[j, 2] = al[lam, 0], al[lam, 1], al[lam, 2]
                a[j, 0], a[j, 1], a[j, 2] = a[j, 0] + 2.0 * f0, a[j, 1] + 2.0 * f1, a[j, 2] + 2.0 * f2
        t0, t1, t2 = _tool(oR, o, joint, tool_p)
        r0, r1, r2 = t0 - o[joint, 0], t1 - o[joint, 1], t2 - o[joint, 2]
        w0, w1, w2 = w[joint, 0], w[joint, 1], w[joint, 2]
        c0, c1, c2 = _cross(w0, w1, w2, r0, r1, r2)
        d0, d1, d2 = _cross(al[joint, 0], al[joint, 1], al[joint, 2], r0, r1, r2)
        e0, e1, e2 = _cross(w0, w1, w2, c0, c1, c2)
        out[i, 0], out[i, 1], out[i, 2] = a[joint, 0] + d0 + e0, a[joint, 1] + d1 + e1, a[joint, 2] + d2 + e2
        out[i, 3], out[i, 4], out[i, 5] = al[joint, 0], al[joint, 1], al[joint, 2]
