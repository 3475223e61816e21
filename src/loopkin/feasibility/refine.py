"""Between the samples: the sampled speed bound's smallest local minima refined by scipy's bounded Brent
(:func:`refined_motions`), each new evaluation one more speed-free motion sample (:class:`BoundAt`), and the
samples put together again (:func:`concat_motions`), for :func:`~loopkin.feasibility.fit.fit`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from loopkin.feasibility.motion import UnitMotion, speed_bounds, unit_motion
from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.paths.plan import Plan
from loopkin.robots import Arm

#: Local minima of the sampled bound within this factor of the smallest are refined between their neighbours.
REFINE_WITHIN = 1.02
#: At most this many of them.
REFINE_MAX = 6
#: Brent's tolerance on u when refining, as a fraction of the bracket (two samples wide). The bound is smooth at its
#: minimum, so an error δu in u moves v by O(δu²): far below 1e-12 relative.
REFINE_XTOL = 1e-9


class BoundAt:
    """The smallest speed bound at one u inside a smooth piece (one extra solve per call): Brent's objective. Every
    motion sample it solved is kept in ``points``."""

    def __init__(self, plan: Plan, arm: Arm, branch: str | None, limits: JointLimits, jerk: bool, task: Any) -> None:
        self.plan, self.arm, self.branch, self.limits, self.jerk, self.task = plan, arm, branch, limits, jerk, task
        self.points: list[UnitMotion] = []

    def motion(self, u: float) -> UnitMotion:
        m = unit_motion(self.plan, self.arm, np.array([u / self.plan.v_max]), self.branch, jerk=self.jerk, **self.task)
        self.points.append(m)
        return m

    def __call__(self, u: float) -> float:
        bounds = speed_bounds(self.motion(u), self.limits)
        return float(min(b.min() for b in bounds.values()))


def concat_motions(parts: Sequence[UnitMotion]) -> UnitMotion:
    """The samples of ``parts`` as one :class:`UnitMotion` (in that order; the jumps, IK and task of the first)."""
    first = parts[0]
    names = ("u", "t_ref", "q", "position", "dq", "ddq", "dddq", "bias", "gravity", "point", "condition")
    cat = {name: np.concatenate([getattr(p, name) for p in parts]) for name in names}
    return UnitMotion(v_ref=first.v_ref, jumps=first.jumps, ik=first.ik, orientation=first.orientation, **cat)


def refined_motions(
    plan: Plan,
    arm: Arm,
    branch: str | None,
    limits: JointLimits,
    jerk: bool,
    task: Any,
    m: UnitMotion,
    piece: FloatArray,
    per_sample: FloatArray,
) -> list[UnitMotion]:
    """The motion samples Brent solved refining the local minima of ``per_sample`` (N,) [m/s], the smallest bound
    at each sample of ``m``, within :data:`REFINE_WITHIN` of the smallest (at most :data:`REFINE_MAX`, the ends
    included), each between its neighbouring samples of the same smooth ``piece`` (N,) of the path."""
    from scipy.optimize import minimize_scalar

    sampled = float(per_sample.min())
    evaluate = BoundAt(plan, arm, branch, limits, jerk, task)
    interior = (per_sample[1:-1] <= per_sample[:-2]) & (per_sample[1:-1] <= per_sample[2:])
    candidates = np.concatenate([[0], np.flatnonzero(interior) + 1, [len(m) - 1]])
    candidates = candidates[per_sample[candidates] <= REFINE_WITHIN * sampled]
    candidates = candidates[np.argsort(per_sample[candidates])][:REFINE_MAX]
    for i in candidates:
        lo_i, hi_i = max(i - 1, 0), min(i + 1, len(m) - 1)
        if piece[lo_i] != piece[i]:
            lo_i = i
        if piece[hi_i] != piece[i]:
            hi_i = i
        if hi_i == lo_i:
            continue
        lo, hi = float(m.u[lo_i]), float(m.u[hi_i])
        minimize_scalar(evaluate, bounds=(lo, hi), method="bounded", options={"xatol": REFINE_XTOL * (hi - lo)})
    return evaluate.points
