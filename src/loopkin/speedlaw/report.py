"""Which limit binds, for the second-order law: the error when no law exists (:class:`SpeedLawInfeasible`, also the
jerk-limited law's; :func:`infeasible`: the kind whose rows alone allow the least speed where the controllable set
is empty, or the corner speed they refuse) and the stretches where each limit is active along a solved law
(:func:`binding`)."""

from __future__ import annotations

import math

import numpy as np

from loopkin.errors import InvalidInput, LoopkinError
from loopkin.inputs import FloatArray
from loopkin.speedlaw.constraints import Kinds
from loopkin.speedlaw.hold import CornerHold
from loopkin.speedlaw.law import Active
from loopkin.speedlaw.reachability import Inequalities

#: A row binds where it is within this fraction of its bound.
ACTIVE = 1e-6


class SpeedLawInfeasible(LoopkinError):
    """No speed law satisfies the limits (and the corner speed): ``joint``, ``quantity``, ``limit`` and the arc
    length ``s`` [m] where it binds."""

    def __init__(self, message: str, *, joint: str, quantity: str, limit: float, s: float, parameter: str) -> None:
        super().__init__(message, parameter=parameter)
        self.joint, self.quantity, self.limit, self.s = joint, quantity, limit, s


def infeasible(
    plan_s: FloatArray, rows_: Inequalities, interval: int, kind: Kinds, held: CornerHold | None
) -> LoopkinError:
    """The error for an empty controllable set at ``interval`` (``rows_`` its rows, alone): the kind whose rows
    alone allow the least x there."""
    i = 0
    best, best_r = math.inf, 0
    for r in range(len(kind)):
        mask = rows_.kind[i] == r
        sum_ab = rows_.alpha[i][mask] + rows_.beta[i][mask]  # x_i = x_{i+1}: u = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            limit = np.where(
                sum_ab > 0.0, rows_.hi[i][mask] / sum_ab, np.where(sum_ab < 0.0, rows_.lo[i][mask] / -sum_ab, np.inf)
            )
        value = float(np.min(limit, initial=np.inf))
        if value < best:
            best, best_r = value, r
    s = float(plan_s[interval])
    if held is not None:
        v = held.speed
        allowed = math.sqrt(max(best, 0.0))
        if v > allowed and any(lo - 1e-12 <= s <= hi + 1e-12 for lo, hi in held.stretches):
            return InvalidInput(
                "corner_speed",
                f"{v:g} m/s is above what {kind.label(best_r)} allows at s = {s:.6g} m ({allowed:.6g} m/s)",
                f"corner_speed <= {allowed:.6g} m/s",
            )
        return SpeedLawInfeasible(
            f"corner_speed: {v:g} m/s cannot be reached or left within the limits near s = {s:.6g} m "
            f"({kind.label(best_r)} binds); lower corner_speed or corner_hold",
            joint=kind.joint[best_r],
            quantity=kind.quantity[best_r],
            limit=float(kind.limit[best_r]),
            s=s,
            parameter="corner_speed",
        )
    return SpeedLawInfeasible(
        f"limits: no speed satisfies {kind.label(best_r)} at s = {s:.6g} m, even at rest (gravity alone exceeds it)",
        joint=kind.joint[best_r],
        quantity=kind.quantity[best_r],
        limit=float(kind.limit[best_r]),
        s=s,
        parameter="limits",
    )


def binding(s: FloatArray, worst: FloatArray, kind: Kinds) -> tuple[Active, ...]:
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
