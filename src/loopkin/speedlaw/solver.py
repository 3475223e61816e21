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
   :data:`BURST` more points on each side at once); re-solve (only the intervals whose rows changed are rebuilt,
   :class:`~loopkin.speedlaw.reachability.IntervalProblem`; only the intervals whose points or node values changed
   are checked again); repeat until no interior point exceeds a limit by more than :data:`TOLERANCE` relative and
   no (interval, kind) near its bound has a probe left whose every point was not within it.

Corner speed: at a loop corner M (passed twice), ``corner_speed`` V fixes x = V² at both passages; ``corner_hold``
D fixes it over the last D metres of the leg into M and the first D metres of the leg out of it (u = 0 there, so
the tool speed is V exactly).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput, LoopkinError
from loopkin.inputs import FloatArray, as_positive
from loopkin.limits import JointLimits
from loopkin.paths.segments import Line
from loopkin.robots import Arm
from loopkin.speedlaw import kernels
from loopkin.speedlaw.constraints import TOOL_ACC_SIDES, Kinds, kinds, rows
from loopkin.speedlaw.joint_path import JointPathSolver, PathPlan
from loopkin.speedlaw.law import Active, NodeLaw, coefficients
from loopkin.speedlaw.reachability import Inequalities, IntervalProblem, Unreachable, inequalities

#: Default number of grid intervals over the path.
GRIDPOINTS = 3000
#: The first and last intervals are this fraction of the grid's spacing, reached in RAMP_STEPS geometric steps.
RAMP = 1e-4
RAMP_STEPS = 4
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
#: Extra probe points on each side of the vertex for an (interval, kind) probed before (:func:`_burst`).
BURST = 2
#: Empty point columns per interval for the probes, kept ahead (measured on the paper's corner at the default grid:
#: an interval takes at most 25 probe points, most none or one; more double the room).
SPARE = 28
#: A row binds where it is within this fraction of its bound.
ACTIVE = 1e-6


class SpeedLawInfeasible(LoopkinError):
    """No speed law satisfies the limits (and the corner speed): ``joint``, ``quantity``, ``limit`` and the arc
    length ``s`` [m] where it binds."""

    def __init__(self, message: str, *, joint: str, quantity: str, limit: float, s: float, parameter: str) -> None:
        super().__init__(message, parameter=parameter)
        self.joint, self.quantity, self.limit, self.s = joint, quantity, limit, s


@dataclass(frozen=True)
class CornerHold:
    """Stretches [m] of arc length where x = V² is fixed: ``stretches`` ((start, end), …), ``speed`` V [m/s]."""

    speed: float
    stretches: tuple[tuple[float, float], ...]


def held_stretches(plan: PathPlan, corner_speed: float | None, hold: float | None) -> CornerHold | None:
    """The held stretches of ``plan`` for ``corner_speed`` V [m/s] and ``hold`` D [m] (see the module docstring).

    Raises :class:`InvalidInput` naming ``corner_speed`` (not positive and finite, or the plan has no loop corner)
    or ``corner_hold`` (given without a corner speed, not positive, or longer than a leg next to M).
    """
    if corner_speed is None:
        if hold is not None:
            raise InvalidInput("corner_hold", "given without corner_speed", "corner_speed V with corner_hold D")
        return None
    speed = as_positive("corner_speed", corner_speed, "m/s")
    d = 0.0 if hold is None else as_positive("corner_hold", hold, "m")
    loops = [m for m in plan.marks if len(m.passages) == 2]
    if not loops:
        raise InvalidInput("corner_speed", "the path has no loop corner", "a path with at least one loop corner")
    path = plan.path
    starts = path.starts
    stretches: list[tuple[float, float]] = []
    for mark in loops:
        s1, s2 = (float(v) for v in plan.sample(np.array([t for _, t in mark.passages])).distance)
        into = int(np.argmin(np.abs(starts[1:] - s1)))  # the piece that ends at the first passage
        out = int(np.argmin(np.abs(starts[:-1] - s2)))  # the piece that starts at the second
        for k, label in ((into, "into"), (out, "out of")):
            segment = path.pieces[k].segment
            if d > 0.0 and (not isinstance(segment, Line) or segment.length < d):
                raise InvalidInput("corner_hold", f"{d:g} m is longer than the straight leg {label} {mark.label} "
                                   f"({segment.length:.6g} m)", f"corner_hold <= {segment.length:.6g} m")  # fmt: skip
        stretches += [(s1 - d, s1), (s2, s2 + d)]
    return CornerHold(speed=speed, stretches=tuple(stretches))


def _grid(plan: PathPlan, gridpoints: int, held: CornerHold | None) -> tuple[FloatArray, NDArray[np.intp]]:
    """(I + 1,) nodes [m] and (I,) the piece of each interval: about ``gridpoints`` intervals, uniform in s
    between the breaks (piece joins and held-stretch ends)."""
    starts = plan.path.starts
    length = float(starts[-1])
    extra = [v for st in (held.stretches if held else ()) for v in st]
    breaks = np.unique(np.clip(np.concatenate([starts, extra]), 0.0, length))
    nodes: list[FloatArray] = [np.array([0.0])]
    pieces: list[NDArray[np.intp]] = []
    for lo, hi in itertools.pairwise(breaks):
        if hi - lo <= 1e-12 * length:
            continue
        count = max(2, math.ceil(gridpoints * (hi - lo) / length))
        nodes.append(np.linspace(lo, hi, count + 1)[1:])
        k = int(np.clip(np.searchsorted(starts, 0.5 * (lo + hi), side="right") - 1, 0, len(starts) - 2))
        pieces.append(np.full(count, k))
    s = np.concatenate(nodes)
    s[-1] = length
    piece = np.concatenate(pieces)
    # Short intervals at both ends (RAMP × the first interval, then ×10 up to it): the constant-jerk ramps from and
    # to rest cost time ∝ √Δ, so they are made short.
    d0, d1 = s[1] - s[0], s[-1] - s[-2]
    head = d0 * RAMP ** (np.arange(RAMP_STEPS, 0, -1) / RAMP_STEPS)
    tail = length - d1 * RAMP ** (np.arange(1, RAMP_STEPS + 1) / RAMP_STEPS)
    s = np.concatenate([[0.0], head, s[1:-1], tail, [length]])
    piece = np.concatenate([np.full(RAMP_STEPS, piece[0]), piece, np.full(RAMP_STEPS, piece[-1])])
    return s, piece


def _evaluate(solve: JointPathSolver, s: FloatArray, piece: NDArray[np.intp], w: FloatArray, limits: JointLimits,
              kind: Kinds, width: int = 0) -> tuple[FloatArray, ...]:  # fmt: skip
    """(I, P, R) A, B, C at fractions ``w`` (P,) of every interval; with ``width`` > P, (I, width, R) arrays whose
    further columns are left unwritten (room for more points)."""
    delta = np.diff(s)
    sigma = (s[:-1, None] + w[None, :] * delta[:, None]).ravel()
    pieces = np.repeat(piece, w.size)
    # A node shared by two intervals of one piece is solved once (the IK is pointwise), in order of arc length.
    order = np.lexsort((sigma, pieces))
    first = np.ones(sigma.size, dtype=bool)
    first[1:] = (np.diff(sigma[order]) != 0.0) | (np.diff(pieces[order]) != 0)
    unique = order[first]
    back = np.empty(sigma.size, dtype=np.intp)
    back[order] = np.cumsum(first) - 1
    samples = solve(pieces[unique], sigma[unique])
    r = rows(samples, limits, kind)
    shape = (s.size - 1, w.size, len(kind))
    if width <= w.size:
        return r.A[back].reshape(shape), r.B[back].reshape(shape), r.C[back].reshape(shape)
    out = []
    for m in (r.A, r.B, r.C):
        room = np.empty((shape[0], width, shape[2]))
        np.take(m, back.reshape(shape[:2]), axis=0, out=room[:, : w.size])
        out.append(room)
    return tuple(out)


def _violation(A: FloatArray, B: FloatArray, C: FloatArray, w: FloatArray, s: FloatArray, x: FloatArray,
               kind: Kinds, index: NDArray[np.intp] | None = None) -> FloatArray:  # fmt: skip
    """(I, P, R) how far each row exceeds its bound at the points, relative to the bound (≤ 0 when within); with
    ``index``, the points are those of the intervals ``index`` (one row each)."""
    at = np.arange(s.size - 1) if index is None else index
    c = coefficients(np.diff(s), w, at)
    u = c.u0 * x[at, None] + c.u1 * x[at + 1, None]
    xs = c.x0 * x[at, None] + c.x1 * x[at + 1, None]
    value = A * u[:, :, None] + B * xs[:, :, None] + C
    scale = np.maximum(np.abs(kind.hi), np.where(np.isfinite(kind.lo), np.abs(kind.lo), 0.0))
    with np.errstate(invalid="ignore"):
        over = np.maximum(value - kind.hi, kind.lo - value) / scale
    return np.asarray(np.nan_to_num(over, nan=-np.inf))


def _fail(plan_s: FloatArray, rows_: Inequalities, interval: int, kind: Kinds,
          held: CornerHold | None) -> LoopkinError:  # fmt: skip
    """The error for an empty controllable set at ``interval`` (``rows_`` its rows, alone): the kind whose rows
    alone allow the least x there."""
    i = 0
    best, best_r = math.inf, 0
    for r in range(len(kind)):
        mask = rows_.kind[i] == r
        sum_ab = rows_.alpha[i][mask] + rows_.beta[i][mask]  # x_i = x_{i+1}: u = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            limit = np.where(sum_ab > 0.0, rows_.hi[i][mask] / sum_ab,
                             np.where(sum_ab < 0.0, rows_.lo[i][mask] / -sum_ab, np.inf))  # fmt: skip
        value = float(np.min(limit, initial=np.inf))
        if value < best:
            best, best_r = value, r
    s = float(plan_s[interval])
    if held is not None:
        v = held.speed
        allowed = math.sqrt(max(best, 0.0))
        if v > allowed and any(lo - 1e-12 <= s <= hi + 1e-12 for lo, hi in held.stretches):
            return InvalidInput("corner_speed", f"{v:g} m/s is above what {kind.label(best_r)} allows at "
                                f"s = {s:.6g} m ({allowed:.6g} m/s)", f"corner_speed <= {allowed:.6g} m/s")  # fmt: skip
        return SpeedLawInfeasible(
            f"corner_speed: {v:g} m/s cannot be reached or left within the limits near s = {s:.6g} m "
            f"({kind.label(best_r)} binds); lower corner_speed or corner_hold",
            joint=kind.joint[best_r], quantity=kind.quantity[best_r], limit=float(kind.limit[best_r]), s=s,
            parameter="corner_speed")  # fmt: skip
    return SpeedLawInfeasible(
        f"limits: no speed satisfies {kind.label(best_r)} at s = {s:.6g} m, even at rest (gravity alone exceeds it)",
        joint=kind.joint[best_r], quantity=kind.quantity[best_r], limit=float(kind.limit[best_r]), s=s,
        parameter="limits")  # fmt: skip


def _binding(s: FloatArray, worst: FloatArray, kind: Kinds) -> tuple[Active, ...]:
    """Per kind, the stretches of intervals where some point is within :data:`ACTIVE` of the bound (``worst``
    (I, R) each row's largest relative use over the interval's points)."""
    near = worst > -ACTIVE  # (I, R)
    out = []
    # One entry per limit: the rows of one limit (the tool-acceleration polygon's) are merged.
    limits = dict.fromkeys(zip(kind.joint, kind.quantity, strict=True))
    for joint, quantity in limits:
        of = [r for r in range(len(kind)) if (kind.joint[r], kind.quantity[r]) == (joint, quantity)]
        on = np.flatnonzero(near[:, of].any(axis=1))
        if on.size == 0:
            continue
        cuts = np.flatnonzero(np.diff(on) > 1) + 1
        stretches = tuple((float(s[g[0]]), float(s[g[-1] + 1])) for g in np.split(on, cuts))
        out.append(Active(joint, quantity, float(kind.limit[of[0]]), stretches))
    return tuple(out)


def fastest(
    plan: PathPlan, arm: Arm, *, gridpoints: int = GRIDPOINTS, limits: JointLimits | None = None,
    tool_speed_max: float | None = None, corner_speed: float | None = None, corner_hold: float | None = None,
    check: int = CHECK, branch: str | None = None, ik: str | None = None, orientation: str | None = None,
    tool_acc_max: float | None = None, tool_acc_sides: int = TOOL_ACC_SIDES,
) -> NodeLaw:  # fmt: skip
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
    s, piece = _grid(plan, gridpoints, held)
    ends = np.array([0.0, 1.0])
    inner = np.arange(1, check) / check
    w0 = np.concatenate([ends, inner])
    solve = JointPathSolver(plan, arm, branch=branch, ik=ik, orientation=orientation)  # the setup once
    A, B, C = _evaluate(solve, s, piece, w0, table, kind, w0.size + SPARE)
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
    probe_i, probe_w, probe_r = np.zeros(n * len(kind), dtype=np.intp), np.zeros(n * len(kind)), \
        np.zeros(n * len(kind), dtype=np.intp)  # fmt: skip
    while True:
        try:
            x = problem.solve(fix_lo, fix_hi)
        except Unreachable as e:
            i = np.array([e.interval])
            pad = np.isnan(w[i])[:, :, None]
            A_i, B_i, C_i = (np.where(pad, np.nan, m[i]) for m in (A, B, C))
            rows_i = inequalities(coefficients(delta, w[i], i), A_i, B_i, C_i, margin_kind.lo, margin_kind.hi,
                                  con[i])  # fmt: skip
            raise _fail(s, rows_i, e.interval, kind, held) from None
        # Cuts (every violated check point becomes a constraint of its kind, in ``con``) and probes (where the
        # violation's parabola peaks), found in one compiled pass over the points of the intervals whose points or
        # node values changed since the last check: elsewhere its outcome stands (cuts made, probes made and judged).
        active = changed | (x[:-1] != x_last[:-1]) | (x[1:] != x_last[1:])
        x_last = x
        changed = np.zeros(n, dtype=bool)
        cuts, count = kernels.check(active, A, B, C, w, law.u0, law.u1, law.x0, law.x1, x, kind.lo, kind.hi, scale,
                                    con, done, TOLERANCE, PROBE_LEVEL, NEAR, CONVERGED, changed, worst, probe_i,
                                    probe_w, probe_r)  # fmt: skip
        if (cuts == 0 and count == 0) or rounds >= MAX_ROUNDS:
            break
        rounds += 1
        # Probes: on the true functions (new IK points), made constraints where they exceed the bound.
        at_i, at_w, at_r = probe_i[:count].copy(), probe_w[:count].copy(), probe_r[:count].copy()
        if count:
            at_i, at_w, at_r = _burst(w, at_i, at_w, at_r, probed)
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
                A, B, C = _room((A, B, C), w.shape[1])
            first_free = w.shape[1] - np.isnan(w).sum(axis=1)
            rank = np.arange(at_i.size) - np.searchsorted(at_i, at_i)
            col = first_free[at_i] + rank
            w[at_i, col], A[at_i, col], B[at_i, col], C[at_i, col] = at_w, got.A, got.B, got.C
            # Where every probe of an (interval, kind) is within its bound, the peak was found: that pair is done.
            # (Not where only some are: the burst's points bracket a peak that moves as x changes between rounds,
            # and one of them within the bound says nothing of the peak beyond it.)
            value = _violation(A[at_i, col][:, None], B[at_i, col][:, None], C[at_i, col][:, None],
                               w[at_i, col][:, None], s, x, kind, at_i)[:, 0, :]  # fmt: skip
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
    return NodeLaw(s=s, x=x, piece=piece, binding=_binding(s, worst, kind), refinements=rounds)


def _room(arrays: tuple[FloatArray, ...], width: int) -> tuple[FloatArray, ...]:
    """The (I, P, R) ``arrays`` copied into (I, ``width``, R) ones whose further columns are left unwritten."""
    out = []
    for m in arrays:
        room = np.empty((m.shape[0], width, m.shape[2]))
        room[:, : m.shape[1]] = m
        out.append(room)
    return tuple(out)


def _burst(w: FloatArray, at_i: NDArray[np.intp], at_w: FloatArray, at_r: NDArray[np.intp],
           probed: NDArray[np.intp]) -> tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]:  # fmt: skip
    """The probes (interval, w, kind) with, for each (interval, kind) probed before (a peak the parabolas approach
    slowly, as next to a node, or one that moves as x changes between rounds), :data:`BURST` more points on each
    side of the vertex, between it and the nearest existing point there, at 1/4, 1/16… of that distance from the
    point: one round instead of as many halvings, whichever way the peak moves. Every point is a true constraint
    point (the limits hold everywhere), so the answer is the one the halvings approach."""
    again = probed[at_i, at_r] > 0
    if not again.any():
        return at_i, at_w, at_r
    ii, ww, rr = at_i[again], at_w[again], at_r[again]
    wi = w[ii]
    with np.errstate(invalid="ignore"):  # NaN: unused columns
        below = np.nanmax(np.where(wi < ww[:, None], wi, -np.inf), axis=1)  # w = 0 is always a point
        above = np.nanmin(np.where(wi > ww[:, None], wi, np.inf), axis=1)  # and w = 1
    steps = 0.25 ** np.arange(1, BURST + 1)
    extra = np.concatenate([below[:, None] + (ww - below)[:, None] * steps[None, :],
                            above[:, None] + (ww - above)[:, None] * steps[None, :]], axis=1)  # fmt: skip
    return (np.concatenate([at_i, np.repeat(ii, 2 * BURST)]), np.concatenate([at_w, extra.ravel()]),
            np.concatenate([at_r, np.repeat(rr, 2 * BURST)]))  # fmt: skip


def names(binding: Sequence[Active]) -> list[str]:
    """``joint quantity`` of each binding limit, for reports."""
    return [f"{a.joint} {a.quantity}" for a in binding]
