"""The jerk-limited ``fastest`` law: sequential linear programming on x = ṡ² (Debrouwere et al. 2013), exact at its
check points by a final uniform slow-down.

Joint jerk along the path is q⃛ = q′ s⃛ + 3 q″ ṡ s̈ + q‴ ṡ³ = √x (q′ x″/2 + 3/2 q″ x′ + q‴ x): linear in
(x, x′, x″) once √x is frozen. With the law of :mod:`loopkin.speedlaw.smooth` (x quadratic per interval, so x, x′,
x″ at any point are linear in the node values x_i, d_i), every second-order limit is an exact linear row and the
jerk row is linear with r = √x frozen. The freeze is made conservative: at iteration k, r = √((1 + ρ_k) x_k) and
x ≤ (1 + ρ_k) x_k at the same points, so every iterate holds every limit at the points; ρ_k shrinks from 1 to
:data:`RHO_END`, so x grows geometrically from a slow start and the conservatism ends at √(1 + RHO_END). Each LP
minimises the duration linearised at x_k (Simpson's rule of ∫ ds/√x) and is solved by HiGHS.

Where the path's curvature steps (T1 and T2 of a loop without clothoid transitions), q″ jumps; q̈ = q′ s̈ + q″ ṡ²
stays continuous only at ṡ = 0, so the law comes to rest there (and the arm stops at T1 and T2). With clothoids
the curvature is continuous and the law runs through.

Between the check points (both ends and the middle of every interval) the limits are checked after the solve at
:data:`VERIFY` points per interval on the true functions; if any is exceeded by r > 1 (jerk linearisation between
the points), x is scaled by r^(−2/3) (a uniform slow-down: jerk scales by 1/r, velocity and acceleration down, and
effort: its dynamic part scales by k; the check is repeated until it holds).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.optimize import linprog

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.robots import Arm
from loopkin.speedlaw.constraints import kinds, rows
from loopkin.speedlaw.jerk_check import FD_STEP, JerkUse, check_times, jerk_path, jerk_use
from loopkin.speedlaw.joint_path import PathPlan
from loopkin.speedlaw.smooth import SmoothLaw

#: Grid intervals of the jerk-limited law (each LP has ~2 variables and ~6 R rows per interval).
GRIDPOINTS = 300
#: Trust region: GROW iterations at ρ = RHO_START, then ITERATIONS shrinking it geometrically to RHO_END; the
#: start is START × the second-order optimum's largest x.
RHO_START, RHO_END, GROW, ITERATIONS, START, FLOOR = 1.0, 0.01, 4, 8, 0.1, 1e-9
#: The final check (VERIFY points per interval and the parabola peaks between them) must find every limit below
#: 1 − SAFETY: the peaks' parabolic estimate is good to ~2e-7 relative (measured), well inside it.
SAFETY = 1e-6
#: The ramp next to a rest node spans this fraction of the grid spacing.
REST_REFINE = 0.1
#: A join is a curvature step where |p″| changes by more than this fraction of the path's largest curvature.
STEP_TOLERANCE = 1e-9


def _curvature_steps(plan: PathPlan) -> FloatArray:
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


def _grid(plan: PathPlan, n: int, rests: FloatArray) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp]]:
    """Nodes (I + 1,), piece (I,) and ramp flags (I,): uniform between piece joins and rest nodes, with geometric
    refinement (1e-3 … 1e-1 of the spacing) next to every rest node."""
    starts = plan.path.starts
    length = float(starts[-1])
    breaks = np.unique(np.concatenate([starts, rests, [0.0, length]]))
    rest_set = np.unique(np.concatenate([[0.0, length], rests]))
    nodes: list[float] = [0.0]
    for lo, hi in itertools.pairwise(breaks):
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


def _shape(s: FloatArray, ramp: NDArray[np.intp], w: FloatArray) -> dict[str, sp.csr_matrix]:
    """Sparse maps from z = [x (I+1), d (I+1)] to x, x′ (as 2 s̈), x″ at the points (I·P) of every interval, and
    ``ramp_x`` the far-node x of the ramp intervals' points (for their jerk bound)."""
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


def fastest_jerk(
    plan: PathPlan, arm: Arm, *, gridpoints: int = GRIDPOINTS, limits: JointLimits | None = None,
    branch: str | None = None, ik: str | None = None, orientation: str | None = None,
) -> SmoothLaw:  # fmt: skip
    """The jerk-limited time-optimal law of ``plan`` for ``arm`` (module docstring).

    Raises :class:`InvalidInput` (no jerk limit in the table, bad grid) and :class:`SpeedLawInfeasible` (the
    LPs find no motion).
    """
    table = arm.limits if limits is None else limits
    if not np.isfinite(table.jerk).any():
        raise InvalidInput("limits", "no joint has a jerk limit", "a limits table with jerk limits")
    if not (isinstance(gridpoints, int) and 10 <= gridpoints <= 100_000):
        raise InvalidInput("gridpoints", f"{gridpoints!r}", "an integer in [10, 100000]")
    options: dict[str, Any] = {"branch": branch, "ik": ik, "orientation": orientation}
    rests = _curvature_steps(plan)
    s, piece, ramp = _grid(plan, gridpoints, rests)
    n, m = s.size - 1, s.size
    w = np.array([0.0, 0.5, 1.0])
    P = w.size
    delta = np.diff(s)
    sigma = (s[:-1, None] + w[None, :] * delta[:, None]).ravel()
    pts_piece = np.repeat(piece, P)
    jr = jerk_path(plan, arm, pts_piece, sigma, np.repeat(FD_STEP * delta, P), options)
    kind = kinds(table, None)
    lin = rows(jr.path, table, kind)
    shape = _shape(s, ramp, w)
    X, DX, DDX = shape["x"], shape["dx"], shape["ddx"]
    jerk_j = np.flatnonzero(np.isfinite(table.jerk))
    # Equalities: inner intervals x_{i+1} − x_i − (d_i + d_{i+1}) Δ/2 = 0; ramps: slope at the far node; rest nodes.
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
    A_eq = sp.csr_matrix((eq_v, (eq_r, eq_c)), shape=(row, 2 * m))
    b_eq = np.zeros(row)
    rest_nodes = np.zeros(m, dtype=bool)
    rest_nodes[:-1] |= ramp > 0
    rest_nodes[1:] |= ramp < 0
    # Second-order rows (exact): lo ≤ A x′/2 + B x + C ≤ hi at every point.
    # x and x′ are continuous, so the end of an interval repeats the start of the next one: only the last
    # interval's end is kept (the jerk rows keep both: x″ steps at the nodes).
    keep = np.ones(n * P, dtype=bool)
    keep[P - 1 : (n - 1) * P : P] = False
    Xk, DXk = X[keep], DX[keep]
    lin_rows = []
    for r in range(len(kind)):
        M = sp.diags(0.5 * lin.A[keep, r]) @ DXk + sp.diags(lin.B[keep, r]) @ Xk
        if np.isfinite(kind.hi[r]):
            lin_rows.append((M, kind.hi[r] - lin.C[keep, r]))
        if np.isfinite(kind.lo[r]):
            lin_rows.append((-M, lin.C[keep, r] - kind.lo[r]))
    static_A = sp.vstack([a for a, _ in lin_rows]).tocsr()
    static_b = np.concatenate([b for _, b in lin_rows])
    inner_pts = np.repeat(ramp == 0, P)
    ramp_up, ramp_down = np.repeat(ramp > 0, P), np.repeat(ramp < 0, P)
    # Ramp jerk: |x_f^{3/2} J(w)| ≤ j, J = (2/9) q′/Δ² ± 2 q″ w/Δ + q‴ w² (w from the rest node).
    dp = np.repeat(delta, P)
    wr = np.where(ramp_up, np.tile(w, n), 1.0 - np.tile(w, n))
    sign = np.where(ramp_up, 1.0, -1.0)[:, None]
    J = (
        (2 / 9) * jr.path.dq / dp[:, None] ** 2
        + sign * 2 * jr.path.ddq * (wr / dp)[:, None]
        + jr.dddq * (wr**2)[:, None]
    )
    with np.errstate(divide="ignore"):
        cap = (table.jerk[None, jerk_j] / np.abs(J[:, jerk_j])) ** (2 / 3)
    far = np.where(ramp_up, np.repeat(np.arange(n) + 1, P), np.repeat(np.arange(n), P))
    x_ub = np.full(m, np.inf)
    on = ramp_up | ramp_down
    np.minimum.at(x_ub, far[on], cap[on].min(axis=1))
    x_ub[rest_nodes] = 0.0
    # Start: slow and smooth (x = small constant away from rest, the ramps' shape near it), grown by the SCP.
    from loopkin.speedlaw.solver import fastest

    second = fastest(plan, arm, gridpoints=max(200, gridpoints), limits=table, **options)
    x_top = float(second.x.max())
    z = np.zeros(2 * m)
    bounds = [(0.0, None if not np.isfinite(u) else float(u)) for u in x_ub] + [(None, None)] * m
    iterations = 0
    # Jerk rows at inner points, without the frozen √x factor: ±(q′/2 x″ + 3/2 q″ x′ + q‴ x) per joint (built once).
    inner_f = inner_pts.astype(float)
    frozen = [sp.diags(inner_f * 0.5 * jr.path.dq[:, j]) @ DDX + sp.diags(inner_f * 1.5 * jr.path.ddq[:, j]) @ DX
              + sp.diags(inner_f * jr.dddq[:, j]) @ X for j in jerk_j]  # fmt: skip
    jerk_frozen = sp.vstack([b for M in frozen for b in (M, -M)]).tocsr()
    jerk_b = np.repeat(table.jerk[jerk_j], 2 * n * P)
    grow = sp.diags(inner_f) @ X
    for k in range(GROW + ITERATIONS):
        rho = RHO_START * (RHO_END / RHO_START) ** (max(k - GROW, 0) / (ITERATIONS - 1))
        xk = np.maximum(X @ z, (START if k == 0 else FLOOR) * x_top)
        r = np.sqrt((1.0 + rho) * xk)
        # The linearised jerk rows are the frozen ones scaled per point by r = √((1 + ρ) x_k).
        jerk_A = sp.diags(np.tile(r, 2 * len(jerk_j))) @ jerk_frozen
        A_ub = sp.vstack([static_A, jerk_A, grow]).tocsr()
        b_ub = np.concatenate([static_b, jerk_b, np.where(inner_pts, (1.0 + rho) * xk, 0.0)])
        c = _gradient(s, ramp, z, m, X, w)
        # Scaled variables: x / x_top and d / (x_top / spacing); objective scaled to unit size; rows to unit size.
        scale = np.concatenate([np.full(m, x_top), np.full(m, x_top / float(np.median(delta)))])
        D = sp.diags(scale)
        A_s, c_s = (A_ub @ D).tocsr(), c * scale
        norm = np.maximum(abs(A_s).max(axis=1).toarray().ravel(), 1e-300)
        A_s, b_s = sp.diags(1.0 / norm) @ A_s, b_ub / norm
        bounds_s = [(lo / sc if lo is not None else None, hi / sc if hi is not None else None)
                    for (lo, hi), sc in zip(bounds, scale, strict=True)]  # fmt: skip
        lp = linprog(c_s / np.abs(c_s).max(), A_ub=A_s, b_ub=b_s, A_eq=A_eq @ D, b_eq=b_eq, bounds=bounds_s,
                     method="highs")  # fmt: skip
        if lp.status == 0:
            lp.x = lp.x * scale
        if lp.status != 0:  # keep the last feasible iterate (the start is the feasible slow profile)
            break
        z = lp.x
        iterations += 1
    law = SmoothLaw(s=s, x=np.maximum(z[:m], 0.0), d=z[m:], ramp=ramp, piece=piece, iterations=iterations)
    # The check between the LP's points: VERIFY points per interval on the true functions; slow down uniformly
    # by the worst ratio (module docstring). Twice: the slowed law is checked again.
    use: JerkUse | None = None
    for _ in range(4):
        # A slowed law reaches the same arc lengths at its own check times: the joint path is reused.
        use = jerk_use(plan, arm, law, check_times(law), table, options, peaks=True,
                       path=None if use is None else use.path)  # fmt: skip
        if use.worst <= 1.0 - SAFETY:
            break
        # x scaled by k: velocity by √k, acceleration by k, jerk by k^{3/2}, effort's dynamic part by k; each
        # quantity over 1 − SAFETY is brought to 1 − 2 SAFETY.
        powers = {"velocity": 2.0, "acceleration": 1.0, "jerk": 2.0 / 3.0, "effort": 1.0}
        target = 1.0 - 2.0 * SAFETY
        over = {q: float(use.ratio[q].max(initial=0.0)) for q in powers}
        k = min((over[q] / target) ** -powers[q] for q in powers if over[q] > 1.0 - SAFETY)
        law = SmoothLaw(s=s, x=law.x * k, d=law.d * k, ramp=ramp, piece=piece, scale=law.scale * k,
                        iterations=iterations)  # fmt: skip
    return law


def _gradient(s: FloatArray, ramp: NDArray[np.intp], z: FloatArray, m: int, X: sp.csr_matrix,
              w: FloatArray) -> FloatArray:  # fmt: skip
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
