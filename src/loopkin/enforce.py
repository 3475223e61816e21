"""Limit enforcement: a solved path against its arm's :class:`~loopkin.limits.JointLimits` (position, velocity,
acceleration, jerk, effort), raising the first excess as an error that carries its numbers."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from loopkin.arms.base import Arm
from loopkin.errors import JerkImpulse, JointLimitExceeded
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JointJerk, JointTrajectory


class SolvedPath(Protocol):
    """What enforcement reads of a solution (:class:`loopkin.pipeline.ArmSolution` is one): the ``arm``, its
    ``motion`` (q̇, q̈ (N, nv)), ``joint_positions`` (N, nv) [rad or m] and ``tau`` (N, nv) [N·m or N]."""

    @property
    def arm(self) -> Arm: ...

    @property
    def motion(self) -> JointTrajectory: ...

    @property
    def joint_positions(self) -> FloatArray: ...

    @property
    def tau(self) -> FloatArray: ...


def enforce_joint_limits(solution: SolvedPath, jerk: JointJerk | None = None) -> None:
    """Raise :class:`JointLimitExceeded` for the first sample where a joint leaves its position range or exceeds
    its velocity, acceleration, jerk (when ``jerk`` is given) or effort limit (the arm's
    :class:`~loopkin.limits.JointLimits`), or :class:`JerkImpulse` where a jerk-limited joint's acceleration jumps.

    Example
    -------
    ``solve_arm(plan, samples, arm, enforce_limits=False)`` solves without enforcing;
    ``enforce_joint_limits(solution)`` then raises what ``enforce_limits=True`` would have raised.
    """
    m, limits = solution.motion, solution.arm.limits
    values = {"position": solution.joint_positions, "velocity": m.qd, "acceleration": m.qdd, "effort": solution.tau}
    if jerk is not None:
        values["jerk"] = jerk.jerk
    violation = limits.first_violation(m.t, values)
    # An impulse is reported before a velocity, acceleration or effort excess: no speed avoids it, while the hint
    # of those (lower vmax) would only lead to it. A position excess, which no speed avoids either, comes first.
    if jerk is not None and (violation is None or violation.quantity != "position"):
        bad = jerk.impulsive & np.isfinite(limits.jerk)[None, :]
        if bad.any():
            k, j = np.argwhere(bad)[0]
            t_jump = float(jerk.jump_times[k])
            raise JerkImpulse(
                arm=solution.arm.name,
                joint=limits.names[j],
                sample=int(np.searchsorted(m.t, t_jump)),
                t=t_jump,
                jump=float(jerk.jumps[k, j]),
                limit=float(limits.jerk[j]),
            )
    if violation is not None:
        v = violation
        raise JointLimitExceeded(
            arm=solution.arm.name,
            joint=v.joint,
            quantity=v.quantity,
            sample=v.sample,
            t=v.t,
            value=v.value,
            limit=v.limit,
        )
