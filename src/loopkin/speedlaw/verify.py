"""Check a speed law the way ``solve`` would: compose it with the plan, solve the arm at the given times, and measure
every limit — independently of the constraint rows the solver used (its only input is the law itself)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.pipeline import ArmSolution, solve_arm
from loopkin.robots import Arm
from loopkin.speedlaw.joint_path import PathPlan
from loopkin.speedlaw.law import TimeLaw, cartesian


@dataclass(frozen=True)
class Utilisation:
    """Per quantity (velocity, acceleration, effort), ``ratio`` (nv,) the largest |value| / limit over the samples
    (0 where the limit is inf) and ``worst`` the largest over the joints; ``tool_speed`` the largest tool speed
    [m/s]; ``solution`` the arm solved at the samples."""

    ratio: dict[str, FloatArray]
    tool_speed: float
    solution: ArmSolution

    @property
    def worst(self) -> float:
        return max(float(np.max(r, initial=0.0)) for r in self.ratio.values())


def solve_law(plan: PathPlan, arm: Arm, law: TimeLaw, t: Any, **options: Any) -> ArmSolution:
    """``arm`` solved along ``plan`` timed by ``law`` at times ``t`` (N,) [s] (no limit enforcement, no checks)."""
    samples = cartesian(plan, law, t)
    return solve_arm(plan, samples, arm, validate=False, enforce_limits=False, **options)


def utilisation(
    plan: PathPlan, arm: Arm, law: TimeLaw, t: Any, limits: JointLimits | None = None, **options: Any
) -> Utilisation:
    """How close ``law`` comes to each limit of ``limits`` (default the arm's) at times ``t`` [s]."""
    table = arm.limits if limits is None else limits
    solution = solve_law(plan, arm, law, t, **options)
    m = solution.motion
    values = {"velocity": m.qd, "acceleration": m.qdd, "effort": solution.tau}
    ratio = {}
    for name, value in values.items():
        bound = table.bounds(name)[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(bound), np.abs(value) / bound, 0.0)
        ratio[name] = np.asarray(np.max(r, axis=0))
    speed = float(np.linalg.norm(solution.samples.velocity, axis=1).max())
    return Utilisation(ratio=ratio, tool_speed=speed, solution=solution)
