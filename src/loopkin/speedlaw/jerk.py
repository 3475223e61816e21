"""The jerk-limited ``fastest`` law: sequential linear programming on x = ṡ² (Debrouwere et al. 2013), exact at its
check points by a final uniform slow-down.

Joint jerk along the path is q⃛ = q′ s⃛ + 3 q″ ṡ s̈ + q‴ ṡ³ = √x (q′ x″/2 + 3/2 q″ x′ + q‴ x): linear in
(x, x′, x″) once √x is frozen. With the law of :mod:`loopkin.speedlaw.smooth` (x quadratic per interval, so x, x′,
x″ at any point are linear in the node values x_i, d_i), every second-order limit is an exact linear row and the
jerk row is linear with r = √x frozen. The freeze is made conservative: at iteration k, r = √((1 + ρ_k) x_k) and
x ≤ (1 + ρ_k) x_k at the same points, so every iterate holds every limit at the points; ρ_k shrinks from 1 to
:data:`RHO_END`, so x grows geometrically from a slow start and the conservatism ends at √(1 + RHO_END). Each LP
minimises the duration linearised at x_k (Simpson's rule of ∫ ds/√x) and is solved by HiGHS (highspy). The jerk
rows are stored divided by r, so their coefficients are the same in every round and only their bounds (±j/r) and
the trust bounds change: one HiGHS model is kept, and each round's dual simplex starts from the last basis.

Where the path's curvature steps (T1 and T2 of a loop without clothoid transitions), q″ jumps; q̈ = q′ s̈ + q″ ṡ²
stays continuous only at ṡ = 0, so the law comes to rest there (and the arm stops at T1 and T2). With clothoids
the curvature is continuous and the law runs through.

Between the check points (both ends and the middle of every interval) the limits are checked after the solve at
:data:`~loopkin.speedlaw.jerk_check.VERIFY` points per interval on the true functions (q‴ there by differences of
q″ between those points, one IK solve per point: it agrees with the ±step stencil of the tests' checks to ~1e-8 of a
limit), and at every node as the end of the interval before it too (s⃛ steps at the nodes; where jerk rises through
an interval its peak is that limit from the left, which no sample reaches: the UR5 with 5 rad/s³ on every joint
went 1.36e-4 over its limit there, under a check that found 1 − 2e-6); if any is exceeded by r > 1 (jerk
linearisation between the points), x is scaled by r^(−2/3) (a uniform slow-down: jerk scales by 1/r, velocity and
acceleration down, and effort: its dynamic part scales by k; the check is repeated until it holds).

Corner speed V (``corner_speed``, ``corner_hold`` D, as :func:`~loopkin.speedlaw.fastest`): x = V² at both passages
of every loop corner, and x = V², x′ = 0 at every node of the held stretches (their ends are grid nodes), so x ≡ V²
there; at those points √x is known (V), not frozen. The first LP starts from the second-order law under the same
hold instead of the slow start (V² may be far above it). A uniform slow-down would move V, so with held stretches
the final check re-solves the last LP with the bounds of each quantity over its limit tightened instead. The tool
speed bound ``tool_speed_max`` is the row x ≤ V_tool² (|p′| = 1). The tool acceleration bound ``tool_acc_max``: a =
p′ s̈ + p″ ṡ² = p′ x′/2 + p″ x is linear in (x, x′), so the second-order law's inscribed polygon
(:mod:`loopkin.speedlaw.constraints`) gives exact rows at the points; the final check measures the true |a|.

Where each limit binds (:attr:`SmoothLaw.binding`, :func:`~loopkin.speedlaw.jerk_check.binding`) is measured on
the final check's samples: within :data:`~loopkin.speedlaw.jerk_check.ACTIVE` of the highest use the law reaches
(looser than the second-order law's 1e-6: the frozen √x leaves jerk up to 0.5 % below its limit where it binds).
The grid, the law's linear maps and the LP's cost: :mod:`loopkin.speedlaw.jerk_grid`; the LP:
:mod:`loopkin.speedlaw.jerk_lp`; a held corner speed's refusals: :mod:`loopkin.speedlaw.jerk_hold`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import scipy.sparse as sp

from loopkin.errors import InvalidInput
from loopkin.inputs import as_positive
from loopkin.limits import JointLimits
from loopkin.robots import Arm
from loopkin.speedlaw.constraints import kinds, rows
from loopkin.speedlaw.hold import held_stretches
from loopkin.speedlaw.jerk_check import (
    FD_STEP,
    POWERS,
    JerkRows,
    JerkUse,
    binding,
    check_times,
    jerk_path,
    jerk_use,
)
from loopkin.speedlaw.jerk_grid import continuity, curvature_steps, duration_gradient, jerk_grid, point_maps
from loopkin.speedlaw.jerk_hold import check_held, unreached
from loopkin.speedlaw.jerk_lp import WarmLP
from loopkin.speedlaw.joint_path import PathPlan
from loopkin.speedlaw.smooth import SmoothLaw
from loopkin.speedlaw.solver import fastest

#: Grid intervals of the jerk-limited law (each LP has ~2 variables and ~6 R rows per interval).
GRIDPOINTS = 300
#: Trust region: GROW iterations at ρ = RHO_START, then ITERATIONS shrinking it geometrically to RHO_END; the
#: start is START × the second-order optimum's largest x.
RHO_START, RHO_END, GROW, ITERATIONS, START, FLOOR = 1.0, 0.01, 4, 8, 0.1, 1e-9
#: The final check (VERIFY points per interval and the parabola peaks between them) must find every limit below
#: 1 − SAFETY: the peaks' parabolic estimate is good to ~2e-7 relative (measured), well inside it.
SAFETY = 1e-6


def fastest_jerk(
    plan: PathPlan,
    arm: Arm,
    *,
    gridpoints: int = GRIDPOINTS,
    limits: JointLimits | None = None,
    tool_speed_max: float | None = None,
    corner_speed: float | None = None,
    corner_hold: float | None = None,
    branch: str | None = None,
    ik: str | None = None,
    orientation: str | None = None,
    tool_acc_max: float | None = None,
) -> SmoothLaw:
    """The jerk-limited time-optimal law of ``plan`` for ``arm`` (module docstring).

    ``tool_speed_max`` [m/s] bounds the tool speed (x ≤ V², |p′| = 1 along the arc length), ``tool_acc_max``
    [m/s²] the tool acceleration |p′ s̈ + p″ ṡ²| (the second-order law's inscribed polygon,
    :mod:`loopkin.speedlaw.constraints`, with s̈ = x′/2; the final check measures the true norm); ``corner_speed`` V
    [m/s] and ``corner_hold`` D [m] fix x = V² at both passages of every loop corner M and over D metres of the
    legs on each side (x′ = 0 there too, so the tool moves at V exactly), as :func:`~loopkin.speedlaw.fastest`.

    Raises :class:`InvalidInput` (no jerk limit in the table, bad grid, a bad bound or corner option, a corner
    speed above what the limits allow at M, naming the binding joint and limit) and :class:`SpeedLawInfeasible`
    (the LPs find no motion).
    """
    table = arm.limits if limits is None else limits
    if not np.isfinite(table.jerk).any():
        raise InvalidInput("limits", "no joint has a jerk limit", "a limits table with jerk limits")
    if not (isinstance(gridpoints, int) and 10 <= gridpoints <= 100_000):
        raise InvalidInput("gridpoints", f"{gridpoints!r}", "an integer in [10, 100000]")
    tool = None if tool_speed_max is None else as_positive("tool_speed_max", tool_speed_max, "m/s")
    acc = None if tool_acc_max is None else as_positive("tool_acc_max", tool_acc_max, "m/s²")
    held = held_stretches(plan, corner_speed, corner_hold)
    options: dict[str, Any] = {"branch": branch, "ik": ik, "orientation": orientation}
    rests = curvature_steps(plan)
    if held is not None:
        for lo, hi in held.stretches:
            at = rests[(rests >= lo - 1e-12) & (rests <= hi + 1e-12)]
            if at.size:
                raise InvalidInput(
                    "corner_speed",
                    f"the path's curvature steps at s = {at[0]:.6g} m, where the jerk-limited law must stop",
                    "clothoid transitions",
                )
    s, piece, ramp = jerk_grid(plan, gridpoints, rests, held)
    n, m = s.size - 1, s.size
    w = np.array([0.0, 0.5, 1.0])
    P = w.size
    delta = np.diff(s)
    sigma = (s[:-1, None] + w[None, :] * delta[:, None]).ravel()
    pts_piece = np.repeat(piece, P)
    jr = jerk_path(plan, arm, pts_piece, sigma, np.repeat(FD_STEP * delta, P), options)
    kind = kinds(table, tool, acc)
    lin = rows(jr.path, table, kind)
    shape = point_maps(s, ramp, w)
    X, DX, DDX = shape["x"], shape["dx"], shape["ddx"]
    jerk_j = np.flatnonzero(np.isfinite(table.jerk))
    # Equalities: x is C¹ on inner intervals, each ramp's slope at its far node is fixed by its x.
    A_eq, b_eq = continuity(s, ramp)
    rest_nodes = np.zeros(m, dtype=bool)
    rest_nodes[:-1] |= ramp > 0
    rest_nodes[1:] |= ramp < 0
    # Second-order rows (exact): lo ≤ A x′/2 + B x + C ≤ hi at every point.
    # x and x′ are continuous, so the end of an interval repeats the start of the next one: only the last
    # interval's end is kept (the jerk rows keep both: x″ steps at the nodes).
    keep = np.ones(n * P, dtype=bool)
    keep[P - 1 : (n - 1) * P : P] = False
    Xk, DXk = X[keep], DX[keep]
    blocks, lows, highs = [], [], []
    for r in range(len(kind)):
        blocks.append(sp.diags(0.5 * lin.A[keep, r]) @ DXk + sp.diags(lin.B[keep, r]) @ Xk)
        lows.append(kind.lo[r] - lin.C[keep, r])
        highs.append(kind.hi[r] - lin.C[keep, r])
    static_A = sp.vstack(blocks).tocsr()
    static_lo, static_hi = np.concatenate(lows), np.concatenate(highs)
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
    # The second-order law under the same bounds: its largest x scales the start, and it refuses a corner speed
    # above what the second-order limits allow at M (naming the binding joint and limit).
    second = fastest(
        plan,
        arm,
        gridpoints=max(200, gridpoints),
        limits=table,
        tool_speed_max=tool,
        tool_acc_max=acc,
        corner_speed=corner_speed,
        corner_hold=corner_hold,
        **options,
    )
    x_top = float(second.x.max())
    # Held stretches: x = V² at their nodes, x′ = 0 too where the stretch has a length; the points there have x
    # = V² exactly (``fixed``), so √x is not frozen but known, and no trust row applies.
    col_lo = np.concatenate([np.zeros(m), np.full(m, -np.inf)])
    col_hi = np.concatenate([np.where(np.isfinite(x_ub), x_ub, np.inf), np.full(m, np.inf)])
    fixed = np.zeros(n * P, dtype=bool)
    if held is not None:
        v2 = held.speed**2
        for lo, hi in held.stretches:
            nodes = np.flatnonzero((s >= lo - 1e-12) & (s <= hi + 1e-12))
            col_lo[nodes] = col_hi[nodes] = v2
            if hi - lo > 1e-12:
                col_lo[m + nodes] = col_hi[m + nodes] = 0.0
            fixed |= (sigma >= lo - 1e-12) & (sigma <= hi + 1e-12)
        # Points of intervals inside a stretch of positive length: x′ = x″ = 0, so the jerk is V³ q‴ exactly.
        steady = np.zeros(n * P, dtype=bool)
        for lo, hi in held.stretches:
            if hi - lo > 1e-12:
                steady |= np.repeat((s[:-1] >= lo - 1e-12) & (s[1:] <= hi + 1e-12), P)
        check_held(held, jr, table, jerk_j, steady)
    # Scaled variables: x / x_top and d / (x_top / spacing).
    scale = np.concatenate([np.full(m, x_top), np.full(m, x_top / float(np.median(delta)))])
    D = sp.diags(scale)
    # Jerk rows at inner points, without the frozen √x factor: q′/2 x″ + 3/2 q″ x′ + q‴ x per joint, within
    # ±j/r (r = √((1 + ρ) x_k) per point: the row divided by r, so its coefficients stay fixed and only its bounds
    # change between rounds). Trust rows: x ≤ (1 + ρ) x_k at inner points.
    inner = np.flatnonzero(inner_pts)
    frozen = [
        (
            sp.diags(0.5 * jr.path.dq[inner, j]) @ DDX[inner]
            + sp.diags(1.5 * jr.path.ddq[inner, j]) @ DX[inner]
            + sp.diags(jr.dddq[inner, j]) @ X[inner]
        )
        for j in jerk_j
    ]
    lp = WarmLP(
        [(A_eq, b_eq, b_eq), (static_A, static_lo, static_hi)]
        + [(M, None, None) for M in frozen]
        + [(X[inner], None, None)],
        D,
        col_lo,
        col_hi,
    )
    fixed_inner = fixed[inner]
    z = np.zeros(2 * m)
    accepted = (np.zeros(0), np.zeros(0))
    iterations = 0
    jerk_rows = np.concatenate([lp.block(2 + q) for q in range(len(jerk_j))])
    trust_rows = lp.block(2 + len(jerk_j))
    for k in range(GROW + ITERATIONS):
        rho = RHO_START * (RHO_END / RHO_START) ** (max(k - GROW, 0) / (ITERATIONS - 1))
        xk = np.maximum(X[inner] @ z, (START if k == 0 else FLOOR) * x_top)
        u = (1.0 + rho) * xk
        if k == 0 and held is not None:
            # From V² on the held stretches a slow start is out of reach: start from the second-order law's x
            # instead, above every feasible x (it is the largest under fewer limits), so no trust margin is needed.
            u = np.maximum(np.interp(sigma[inner], second.s, second.x), FLOOR * x_top)
        u[fixed_inner] = held.speed**2 if held is not None else 0.0
        bound = np.concatenate([table.jerk[j] / np.sqrt(u) for j in jerk_j])
        trust = np.where(fixed_inner, np.inf, u)
        lp.bounds(
            np.concatenate([jerk_rows, trust_rows]),
            np.concatenate([-bound, np.full(inner.size, -np.inf)]),
            np.concatenate([bound, trust]),
        )
        got = lp.solve(duration_gradient(s, ramp, z, m, X, w))
        if got is None and k == 0 and held is not None:
            raise unreached(
                held,
                lp,
                [lp.block(2 + q) for q in range(len(jerk_j))],
                bound,
                table,
                jerk_j,
                duration_gradient(s, ramp, z, m, X, w),
            )
        if got is None:  # keep the last feasible iterate (the start is the feasible slow profile)
            break
        z, accepted = got, (bound, trust)
        iterations += 1
    law = SmoothLaw(s=s, x=np.maximum(z[:m], 0.0), d=z[m:], ramp=ramp, piece=piece, iterations=iterations)
    # The check between the LP's points: VERIFY points per interval on the true functions; slow down uniformly
    # by the worst ratio (module docstring), or with held stretches (whose speed must stay V) re-solve the last LP
    # with the bounds of each quantity over its limit tightened by that ratio. The new law is checked again.
    use: JerkUse | None = None
    target = 1.0 - 2.0 * SAFETY
    tight = dict.fromkeys(POWERS, 1.0)
    per_kind = keep.sum()
    checked: SmoothLaw | None = None  # the law ``use`` measured

    def measure(candidate: SmoothLaw, path: JerkRows | None = None) -> JerkUse:
        """The final check of ``candidate``: every limit's use at its check times, the peaks between them and every
        node from the left (``path``: the joint path already evaluated at the same arc lengths)."""
        return jerk_use(
            plan,
            arm,
            candidate,
            check_times(candidate),
            table,
            options,
            peaks=True,
            path=path,
            tool_speed_max=tool,
            stencil=False,
            tool_acc_max=acc,
            ends=True,
        )

    for _ in range(4):
        # A slowed law reaches the same arc lengths at its own check times: the joint path is reused.
        use = measure(law, None if use is None else use.path)
        checked = law
        if use.worst <= 1.0 - SAFETY:
            break
        over = {q: float(use.ratio[q].max(initial=0.0)) for q in POWERS if q in use.ratio}
        if held is None:
            # x scaled by k: velocity and tool speed by √k, acceleration by k, jerk by k^{3/2}, effort's dynamic
            # part by k; each quantity over 1 − SAFETY is brought to 1 − 2 SAFETY.
            k = min((over[q] / target) ** -POWERS[q] for q in over if over[q] > 1.0 - SAFETY)
            law = SmoothLaw(
                s=s, x=law.x * k, d=law.d * k, ramp=ramp, piece=piece, scale=law.scale * k, iterations=iterations
            )
            continue
        for q in over:
            if over[q] > 1.0 - SAFETY:
                tight[q] *= target / over[q]
        for r in range(len(kind)):
            f = tight[kind.quantity[r]] ** (2.0 if kind.quantity[r] in ("velocity", "tool speed") else 1.0)
            index = lp.block(1)[r * per_kind : (r + 1) * per_kind]
            lp.bounds(index, kind.lo[r] * f - lin.C[keep, r], kind.hi[r] * f - lin.C[keep, r])
        bound, trust = accepted  # the round that gave z
        lp.bounds(trust_rows, np.full(trust.size, -np.inf), trust)
        lp.bounds(jerk_rows, -bound * tight["jerk"], bound * tight["jerk"])
        lp.columns(
            np.flatnonzero(np.isfinite(x_ub) & (col_lo[:m] != col_hi[:m])),
            x_ub[np.isfinite(x_ub) & (col_lo[:m] != col_hi[:m])] * tight["jerk"] ** (2.0 / 3.0),
        )
        got = lp.solve(duration_gradient(s, ramp, z, m, X, w))
        if got is None:
            raise unreached(
                held,
                lp,
                [lp.block(2 + q) for q in range(len(jerk_j))],
                bound * tight["jerk"],
                table,
                jerk_j,
                duration_gradient(s, ramp, z, m, X, w),
            )
        z = got
        law = SmoothLaw(s=s, x=np.maximum(z[:m], 0.0), d=z[m:], ramp=ramp, piece=piece, iterations=iterations)
        use = None
    if use is None or checked is not law:  # the last round changed the law after its check: measure it again
        use = measure(law)
    return dataclasses.replace(law, binding=binding(law, use, table, tool, acc))
