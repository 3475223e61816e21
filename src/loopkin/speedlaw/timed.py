"""A plan retimed by a speed law: the same geometry, the law's s(t), and the calls every downstream stage makes of
a plan (``sample``, ``times``, ``duration``, ``timing``, ``acceleration_jumps``…), so that ``solve_arm``, its
cross-checks and its limit check run on it unchanged — the hook through which ``solve`` and ``fit`` take
``--speed-law fastest`` once the plan redesign (issue 22) lands."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.geometry import CornerGeometry
from loopkin.inputs import FloatArray, as_positive, as_times
from loopkin.paths.path import CartesianSamples, CornerMark, Path, PathTiming
from loopkin.speedlaw.joint_path import PathPlan
from loopkin.speedlaw.law import TimeLaw, cartesian


@dataclass(frozen=True, eq=False)
class TimedPlan:
    """``plan``'s path timed by ``law``. ``breaks`` (K,) [s]: the times where the law is not smooth (its nodes),
    given as the plan's segment boundaries so that finite-difference checks never straddle one; ``jumps``: those
    where the acceleration steps (every node of the second-order law; none for a jerk-limited one)."""

    plan: PathPlan
    law: TimeLaw
    breaks: FloatArray
    jumps: FloatArray

    @property
    def path(self) -> Path:
        return self.plan.path

    @property
    def geometry(self) -> CornerGeometry | None:
        """The paper's corner geometry for its 3-point loop, else None (as on the plan: ``solve`` orients the tool
        by it, so the retimed plan is solved with the same task as the plan itself)."""
        return self.plan.geometry

    @property
    def frame_corner(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The corner the default tool frame is made from, as the plan's view makes it of this retimed motion (the
        paper's B, M, E; a polyline's best-fit corner of 64 samples of this motion)."""
        return self.plan.view.frame_corner(self)

    @property
    def v_max(self) -> float:
        return float(self.plan.v_max)

    @property
    def duration(self) -> float:
        return float(self.law.duration)

    @property
    def length(self) -> float:
        return float(self.plan.length)

    @functools.cached_property
    def timing(self) -> PathTiming:
        bounds = np.unique(np.concatenate([[0.0], self.breaks, [self.duration]]))
        return PathTiming(boundaries=bounds, shortest_segment=float(np.diff(bounds).min()))

    @property
    def shortest_segment(self) -> float:
        return self.timing.shortest_segment

    @functools.cached_property
    def acceleration_jumps(self) -> FloatArray:
        """Times [s] where the tool's acceleration steps, inside the path."""
        b = self.jumps
        return np.asarray(b[(b > 0.0) & (b < self.duration)])

    def sample(self, t: Any) -> CartesianSamples:
        return cartesian(self.plan, self.law, as_times("t", t, within=(0.0, self.duration)))

    def times(self, dt: Any) -> FloatArray:
        dt = as_positive("dt", dt, "s")
        n = int(np.floor(self.duration / dt + 1e-9))
        t: FloatArray = np.arange(n + 1, dtype=np.float64) * dt
        if self.duration - t[-1] > 1e-9 * dt:
            t = np.append(t, self.duration)
        t[-1] = self.duration
        return t

    def sample_uniform(self, dt: Any) -> CartesianSamples:
        return self.sample(self.times(dt))

    @property
    def markers(self) -> dict[str, FloatArray]:
        markers: dict[str, FloatArray] = self.plan.markers
        return markers

    @property
    def marks(self) -> tuple[CornerMark, ...]:
        return ()


def timed(plan: PathPlan, law: TimeLaw) -> TimedPlan:
    """``plan`` timed by ``law``: a second-order law's acceleration steps at every node, a jerk-limited one's never.

    Examples
    --------
    >>> tp = timed(plan, fastest(plan, arm))  # doctest: +SKIP
    >>> solve_arm(tp, tp.sample_uniform(1e-4), arm).passed  # doctest: +SKIP
    """
    return TimedPlan(plan=plan, law=law, breaks=law.times, jumps=law.acceleration_jumps)
