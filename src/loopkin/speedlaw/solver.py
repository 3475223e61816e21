"""The ``fastest`` speed law: time-optimal s(t) along a plan's path under an arm's limits, exact between gridpoints.

Algorithm (second order: joint velocity, acceleration, effort, tool speed and acceleration):

1. a grid of ``gridpoints`` intervals over the path's arc length, with nodes at every piece join (so the one-sided
   q″ at a curvature step, T1 and T2 of a loop, each constrain their own side) and at the ends of held stretches;
2. the joint path (IK, q′, q″, RNEA split) at both ends of every interval and at ``check`` − 1 interior points;
3. reachability with both ends of each interval as constraints (:mod:`loopkin.speedlaw.reachability`);
4. refinement: every constraint is evaluated at the interior points with the solved (x_i, u_i) — exact, since x is
   linear on the interval — and the worst violated point of each violated interval and kind becomes a constraint of
   that interval; where a row comes within :data:`NEAR` of its bound, the peak of the parabola through the worst
   point and its neighbours is probed on the true functions (new IK points; a peak probed a second time gets
   :data:`~loopkin.speedlaw.probes.BURST` more points on each side at once, :mod:`loopkin.speedlaw.probes`);
   re-solve (only the intervals whose rows changed are rebuilt,
   :class:`~loopkin.speedlaw.reachability.IntervalProblem`; only the intervals whose points or node values changed
   are checked again); repeat until no interior point exceeds a limit by more than :data:`TOLERANCE` relative and
   no (interval, kind) near its bound has a probe left whose every point was not within it.

The grid and its points: :mod:`loopkin.speedlaw.grid`; which limit binds, and the error when none can be met:
:mod:`loopkin.speedlaw.report`.

Corner speed: at a loop corner M (passed twice), ``corner_speed`` V fixes x = V² at both passages; ``corner_hold``
D fixes it over the last D metres of the leg into M and the first D metres of the leg out of it (u = 0 there, so
the tool speed is V exactly; :mod:`loopkin.speedlaw.hold`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.inputs import as_positive
from loopkin.limits import JointLimits
from loopkin.robots import Arm
from loopkin.speedlaw import refine_kernel
from loopkin.speedlaw.constraints import TOOL_ACC_SIDES, kinds, rows
from loopkin.speedlaw.grid import evaluate, grid, room
from loopkin.speedlaw.hold import held_stretches
from loopkin.speedlaw.joint_path import JointPathSolver, PathPlan
from loopkin.speedlaw.law import NodeLaw, coefficients
from loopkin.speedlaw.probes import burst, violation
from loopkin.speedlaw.reachability import IntervalProblem, Unreachable, inequalities
from loopkin.speedlaw.report import binding, infeasible

#: Default number of grid intervals over the path.
GRIDPOINTS = 3000
#: Default interior check points per interval, plus one (``check`` = 2: the midpoint; probes find the peaks).
CHECK = 2
#: A point counts as violated above limit·(1 + TOLERANCE): TOLERANCE < 0 keeps every limit strictly held, so that
#: ``solve``'s own limit check (value ≤ limit, no tolerance), computing the same motion through other floating-point
#: operations, passes.
TOLERANCE = -1e-9
#: The solver tightens every bound by this fraction (below TOLERANCE: the rows alone keep the nodes inside).
MARGIN = 2e-9
#: At most this many refinement rounds (cuts and probes).
MAX_ROUNDS = 40
#: Rows within this fraction of their bound somewhere on an interval are probed for their peak between points.
NEAR = 1e-5
#: A probe is made where the parabola predicts the row above limit·(1 + PROBE_LEVEL).
PROBE_LEVEL = TOLERANCE
#: A probe closer than this fraction of its stencil's width to an existing point is not made (converged).
CONVERGED = 1e-3
#: Empty point columns per interval for the probes, kept ahead (measured on the paper's corner at the default grid:
#: an interval takes at most 25 probe points, most none or one; more double the room).
SPARE = 28


def fastest(
    plan: PathPlan,
    arm: Arm,
    *,
    gridpoints: int = GRIDPOINTS,
    limits: JointLimits | None = None,
    tool_speed_max: float | None = None,
    corner_speed: float | None = None,
    corner_hold: float | None = None,
    check: int = CHECK,
    branch: str | None = None,
    ik: str | None = None,
    orientation: str | None = None,
    tool_acc_max: float | None = None,
    tool_acc_sides: int = TOOL_ACC_SIDES,
) -> NodeLaw:
    """The time-optimal speed law of ``plan`` for ``arm`` (see the module docstring).

    Parameters
    ----------
    plan : the planned path (its geometry only: the paper's law along it is not used).
    arm : the arm; ``limits`` replaces ``arm.limits`` (velocity, acceleration, effort are used).
    gridpoints : about this many grid intervals (≥ 2 per piece).
    tool_speed_max : optional bound on the tool speed [m/s].
    tool_acc_max : optional bound on the tool's acceleration |p̈| [m/s²], as ``tool_acc_sides`` two-sided rows of a
        polygon inscribed in the disc |p̈| ≤ tool_acc_max (:mod:`loopkin.speedlaw.constraints`: never above it).
    corner_speed, corner_hold : the process speed V [m/s] at every loop corner and the hold D [m] (module docstring).
    check : interior check points per interval, plus one (≥ 2).
    branch, ik, orientation : as for :func:`~loopkin.pipeline.solve_arm`.

    Returns
    -------
    NodeLaw : ``law(t, order)``, ``duration`` [s], ``binding``.

    Raises
    ------
    InvalidInput : a bad bound, grid or corner option (naming it), a corner speed above what the limits allow at M.
    SpeedLawInfeasible : the limits (with the corner speed) leave no motion; names the binding joint and limit.

    Examples
    --------
    >>> law = fastest(plan_loop(B, M, E, vmax=0.25, delta=0.02), load_arm("scara"))  # doctest: +SKIP
    >>> law.duration, law(0.05, 1)  # doctest: +SKIP
    """
    if not (isinstance(gridpoints, int) and 2 <= gridpoints <= 1_000_000):
        raise InvalidInput("gridpoints", f"{gridpoints!r}", "an integer in [2, 1000000]")
    if not (isinstance(check, int) and 2 <= check <= 64):
        raise InvalidInput("check", f"{check!r}", "an integer in [2, 64]")
    tool = None if tool_speed_max is None else as_positive("tool_speed_max", tool_speed_max, "m/s")
    acc = None if tool_acc_max is None else as_positive("tool_acc_max", tool_acc_max, "m/s²")
    if not (isinstance(tool_acc_sides, int) and 2 <= tool_acc_sides <= 1024):
        raise InvalidInput("tool_acc_sides", f"{tool_acc_sides!r}", "an integer in [2, 1024]")
    held = held_stretches(plan, corner_speed, corner_hold)
    table = arm.limits if limits is None else limits
    kind = kinds(table, tool, acc, tool_acc_sides)
    margin_kind = dataclasses.replace(kind, lo=kind.lo * (1.0 - MARGIN), hi=kind.hi * (1.0 - MARGIN))
    s, piece = grid(plan, gridpoints, held)
    ends = np.array([0.0, 1.0])
    inner = np.arange(1, check) / check
    w0 = np.concatenate([ends, inner])
    solve = JointPathSolver(plan, arm, branch=branch, ik=ik, orientation=orientation)  # the setup once
    A, B, C = evaluate(solve, s, piece, w0, table, kind, w0.size + SPARE)
    fix_lo, fix_hi = np.zeros(s.size), np.full(s.size, np.inf)
    fix_hi[0] = fix_hi[-1] = 0.0
    if held is not None:
        for lo, hi in held.stretches:
            on = (s >= lo - 1e-12) & (s <= hi + 1e-12)
            fix_lo[on] = fix_hi[on] = held.speed**2
    n = s.size - 1
    # Every point of every interval: fractions w (I, P), coefficients (I, P, R), and whether it is a constraint
    # (else a check point). NaN pads intervals with fewer points; SPARE empty columns are kept for the probes.
    w = np.full((n, w0.size + SPARE), np.nan)
    w[:, : w0.size] = w0
    # A, B, C are read only where w is a number (and ``con`` only true there): the spare columns stay unwritten.
    con = np.zeros(A.shape, dtype=bool)  # (I, P, R): which (point, kind) entries are constraints
    con[:, :3] = True  # both ends and the midpoint (w = 0, 1, 1/2) from the start: one refinement round fewer
    rounds = 0
    done = np.zeros((n, len(kind)), dtype=bool)  # (interval, kind) whose peak a probe found within its bound
    probed = np.zeros((n, len(kind)), dtype=int)  # (interval, kind): how many probes were made
    delta = np.diff(s)
    law = coefficients(delta, w)
    changed = np.ones(n, dtype=bool)  # every interval is checked first
    x_last = np.full(s.size, np.nan)
    problem = IntervalProblem.from_points(law, A, B, C, con, margin_kind.lo, margin_kind.hi)
    scale = np.maximum(np.abs(kind.hi), np.where(np.isfinite(kind.lo), np.abs(kind.lo), 0.0))
    worst = np.zeros((n, len(kind)))
    probe_i, probe_w, probe_r = (
        np.zeros(n * len(kind), dtype=np.intp),
        np.zeros(n * len(kind)),
        np.zeros(n * len(kind), dtype=np.intp),
    )
    while True:
        try:
            x = problem.solve(fix_lo, fix_hi)
        except Unreachable as e:
            i = np.array([e.interval])
            pad = np.isnan(w[i])[:, :, None]
            A_i, B_i, C_i = (np.where(pad, np.nan, m[i]) for m in (A, B, C))
            rows_i = inequalities(coefficients(delta, w[i], i), A_i, B_i, C_i, margin_kind.lo, margin_kind.hi, con[i])
            raise infeasible(s, rows_i, e.interval, kind, held) from None
        # Cuts (every violated check point becomes a constraint of its kind, in ``con``) and probes (where the
        # violation's parabola peaks), found in one compiled pass over the points of the intervals whose points or
        # node values changed since the last check: elsewhere its outcome stands (cuts made, probes made and judged).
        active = changed | (x[:-1] != x_last[:-1]) | (x[1:] != x_last[1:])
        x_last = x
        changed = np.zeros(n, dtype=bool)
        cuts, count = refine_kernel.check(
            active,
            A,
            B,
            C,
            w,
            law.u0,
            law.u1,
            law.x0,
            law.x1,
            x,
            kind.lo,
            kind.hi,
            scale,
            con,
            done,
            TOLERANCE,
            PROBE_LEVEL,
            NEAR,
            CONVERGED,
            changed,
            worst,
            probe_i,
            probe_w,
            probe_r,
        )
        if (cuts == 0 and count == 0) or rounds >= MAX_ROUNDS:
            break
        rounds += 1
        # Probes: on the true functions (new IK points), made constraints where they exceed the bound.
        at_i, at_w, at_r = probe_i[:count].copy(), probe_w[:count].copy(), probe_r[:count].copy()
        if count:
            at_i, at_w, at_r = burst(w, at_i, at_w, at_r, probed)
            np.add.at(probed, (at_i, at_r), 1)
            order = np.lexsort((at_w, at_i))
            at_i, at_w, at_r = at_i[order], at_w[order], at_r[order]
            sigma = s[at_i] + at_w * delta[at_i]
            got = rows(solve(piece[at_i], sigma), table, kind)
            slot = np.zeros(n, dtype=int)
            np.add.at(slot, at_i, 1)
            free = np.isnan(w).sum(axis=1)
            extra = max(0, int((slot - free).max()))
            if extra:
                extra = max(extra + SPARE, w.shape[1])  # doubling: rare, and few times
                w = np.concatenate([w, np.full((n, extra), np.nan)], axis=1)
                con = np.concatenate([con, np.zeros((n, extra, len(kind)), dtype=bool)], axis=1)
                A, B, C = room((A, B, C), w.shape[1])
            first_free = w.shape[1] - np.isnan(w).sum(axis=1)
            rank = np.arange(at_i.size) - np.searchsorted(at_i, at_i)
            col = first_free[at_i] + rank
            w[at_i, col], A[at_i, col], B[at_i, col], C[at_i, col] = at_w, got.A, got.B, got.C
            # Where every probe of an (interval, kind) is within its bound, the peak was found: that pair is done.
            # (Not where only some are: the burst's points bracket a peak that moves as x changes between rounds,
            # and one of them within the bound says nothing of the peak beyond it.)
            value = violation(
                A[at_i, col][:, None],
                B[at_i, col][:, None],
                C[at_i, col][:, None],
                w[at_i, col][:, None],
                s,
                x,
                kind,
                at_i,
            )[:, 0, :]
            hit = value[np.arange(at_i.size), at_r] > TOLERANCE
            con[at_i[hit], col[hit], at_r[hit]] = True
            struck = np.zeros((n, len(kind)), dtype=bool)
            struck[at_i[hit], at_r[hit]] = True
            miss = ~struck[at_i, at_r]
            done[at_i[miss], at_r[miss]] = True
            changed[at_i[hit]] = True
            if extra:
                law = coefficients(delta, w)
            else:  # the coefficients of the new points
                new = np.unique(at_i)
                part = coefficients(delta, w[new], new)
                law.u0[new], law.u1[new], law.x0[new], law.x1[new] = part.u0, part.u1, part.x0, part.x1
        index = np.flatnonzero(changed)
        if index.size:
            part = coefficients(delta, w[index], index)
            problem.update_points(index, part, A[index], B[index], C[index], con[index])
        changed[at_i] = True  # a new point, even within its bound, is checked again (the other kinds' stencils)
    return NodeLaw(s=s, x=x, piece=piece, binding=binding(s, worst, kind), refinements=rounds)
