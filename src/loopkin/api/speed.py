"""Which speed law times the path of a request: :class:`SpeedRequest` (``speed_law``, ``corner_speed``,
``corner_hold``, ``tool_speed_max``, ``tool_acc_max``) and the laws it names, one object each in :data:`SPEED_LAWS`.

``paper`` (the default) keeps the plan as it is: every output byte for byte as before. ``fastest`` retimes the
plan per arm by the time-optimal law of :mod:`loopkin.speedlaw` under that arm's limits table: the jerk-limited
law (:func:`loopkin.speedlaw.fastest_jerk`) where the table has a jerk limit, else the second-order law
(:func:`loopkin.speedlaw.fastest`). The fastest law is sampled at most every :data:`FASTEST_DT` [s]: its
acceleration steps at every grid node (tens of microseconds apart), and the finite-difference cross-checks of
``solve`` (``fd_qd``, ``fd_qdd``, ``power_balance``) fail at 1 ms on it and pass at 0.1 ms (measured on the SCARA
and the paper's corner), so a coarser ``dt`` is replaced by :data:`FASTEST_DT` and the answer says so
(``speed_law.dt``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.params import PARAMS

if TYPE_CHECKING:
    from loopkin.inputs import FloatArray
    from loopkin.limits import JointLimits
    from loopkin.paths.plan import Plan
    from loopkin.robots import Arm
    from loopkin.speedlaw import NodeLaw, SmoothLaw, TimedPlan

#: The coarsest sample period [s] of the fastest law (module docstring).
FASTEST_DT = 1e-4
#: The fields that only the fastest law takes.
FASTEST_ONLY = ("corner_speed", "corner_hold", "tool_speed_max", "tool_acc_max")


@dataclass(frozen=True)
class SpeedRequest:
    """The speed law of a request: ``speed_law`` (a name of :data:`SPEED_LAWS`), the process speed
    ``corner_speed`` V [m/s] at every loop corner M and its hold ``corner_hold`` D [m] along the legs, and a tool
    speed bound ``tool_speed_max`` [m/s] and tool acceleration bound ``tool_acc_max`` [m/s²] (the last four: fastest
    law only; None: not given)."""

    speed_law: str = "paper"
    corner_speed: float | None = None
    corner_hold: float | None = None
    tool_speed_max: float | None = None
    tool_acc_max: float | None = None

    def law(self) -> SpeedLaw:
        """The law this request names, its options checked (:class:`InvalidInput` naming the parameter)."""
        for name in ("speed_law", *FASTEST_ONLY):
            PARAMS[name].check(getattr(self, name))
        if self.speed_law not in SPEED_LAWS:
            raise InvalidInput("speed_law", f"unknown speed law {self.speed_law!r}", " or ".join(SPEED_LAWS))
        law = SPEED_LAWS[self.speed_law]
        law.check(self)
        return law


class SpeedLaw(Protocol):
    """A speed law a request can name: checks its options and times a plan for one arm."""

    @property
    def name(self) -> str:
        """The law's ``speed_law`` value."""

    def check(self, request: SpeedRequest) -> None:
        """Refuse options this law does not take (:class:`InvalidInput`)."""

    @property
    def per_arm(self) -> bool:
        """Whether the law times the plan for each arm (under its limits), or once for every arm."""

    def dt(self, dt: float) -> float:
        """The sample period [s] this law is solved at when ``dt`` [s] is asked for."""

    def shortest_segment(self, trajectory: Plan) -> float:
        """The duration [s] of the shortest segment of the path as ``trajectory`` (a plan this law timed) passes
        it: what ``dt`` must resolve (:func:`loopkin.api.solve.check_resolution`)."""

    def timed(
        self, plan: Plan, arm: Arm | None, request: SpeedRequest, *, limits: JointLimits | None = None, **task: Any
    ) -> Plan:
        """``plan`` timed for ``arm`` (``task``: ``branch``, ``ik``, ``orientation`` as for ``solve_arm``; None: for
        every arm, which only a law that is not :attr:`per_arm` takes): a plan, or an object that answers every
        call ``solve_arm`` makes of one (:class:`loopkin.speedlaw.TimedPlan`)."""

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        """What the JSON of ``solve`` adds under ``speed_law`` (None: nothing, the output as before)."""


@dataclass(frozen=True)
class PaperLaw:
    """The paper's law: the plan as planned (7th-degree ramps, constant ``vmax`` wherever the tool moves)."""

    name: str = "paper"
    per_arm: bool = False

    def check(self, request: SpeedRequest) -> None:
        for name in FASTEST_ONLY:
            if getattr(request, name) is not None:
                raise InvalidInput(
                    name,
                    "the paper's law moves at vmax everywhere",
                    f"{name} with speed_law fastest",
                    related=("speed_law",),
                )

    def dt(self, dt: float) -> float:
        return dt

    def shortest_segment(self, trajectory: Plan) -> float:
        return trajectory.shortest_segment

    def timed(
        self, plan: Plan, arm: Arm | None, request: SpeedRequest, *, limits: JointLimits | None = None, **task: Any
    ) -> Plan:
        return plan

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        return None


@dataclass(frozen=True)
class FastestLaw:
    """The time-optimal law under the arm's limits (module docstring)."""

    name: str = "fastest"
    per_arm: bool = True

    def check(self, request: SpeedRequest) -> None:
        if request.corner_hold is not None and request.corner_speed is None:
            raise InvalidInput(
                "corner_hold",
                "given without corner_speed",
                "corner_speed V with corner_hold D",
                related=("corner_speed",),
            )

    def dt(self, dt: float) -> float:
        return min(dt, FASTEST_DT)

    def shortest_segment(self, trajectory: Plan) -> float:
        # The retimed plan's own segments are the law's grid intervals (tens of µs: finite differences must not
        # straddle them); what dt must resolve are the path's segments, timed by the law.
        return float(np.diff(segment_times(cast("TimedPlan", trajectory))).min())

    def solve(
        self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None, **task: Any
    ) -> NodeLaw | SmoothLaw:
        """The law of ``plan`` for ``arm``: jerk-limited where ``limits`` (default the arm's) has a jerk limit."""
        from loopkin.speedlaw import fastest, fastest_jerk

        table = arm.limits if limits is None else limits
        law = fastest_jerk if np.isfinite(table.jerk).any() else fastest  # jerk limits: the third-order law
        return law(
            plan,
            arm,
            limits=table,
            tool_speed_max=request.tool_speed_max,
            tool_acc_max=request.tool_acc_max,
            corner_speed=request.corner_speed,
            corner_hold=request.corner_hold,
            **task,
        )

    def retime(
        self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None, **task: Any
    ) -> TimedPlan:
        """``plan`` timed by :meth:`solve`'s law."""
        from loopkin.speedlaw import timed

        return timed(plan, self.solve(plan, arm, request, limits=limits, **task))

    def timed(
        self, plan: Plan, arm: Arm | None, request: SpeedRequest, *, limits: JointLimits | None = None, **task: Any
    ) -> Plan:
        if arm is None:
            raise InvalidInput(
                "arm",
                f"speed_law {self.name} times the path for an arm",
                f"arm NAME with speed_law {self.name}",
                related=("speed_law",),
            )
        # A TimedPlan answers every call solve_arm and the cross-checks make of a Plan (loopkin.speedlaw.timed).
        return cast("Plan", self.retime(plan, arm, request, limits=limits, **task))

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        record = {
            "name": self.name,
            "dt": dt,
            "duration": plan.duration,
            "corner_speed": request.corner_speed,
            "corner_hold": request.corner_hold,
            "tool_speed_max": request.tool_speed_max,
        }
        if request.tool_acc_max is not None:  # only when given: every earlier answer stays as it was
            record["tool_acc_max"] = request.tool_acc_max
        return record


def segment_times(trajectory: TimedPlan) -> FloatArray:
    """(P + 1,) the times [s] at which ``trajectory``'s law reaches the start of each segment of its path and the
    end: s(t) = start, solved by bisection on the law (s is non-decreasing), to 1e-15 of the duration."""
    starts = np.asarray(trajectory.plan.path.starts, dtype=np.float64)
    law, duration = trajectory.law, trajectory.duration
    lo, hi = np.zeros(starts.size), np.full(starts.size, duration)
    for _ in range(60):  # 2⁻⁶⁰ of the duration
        mid = 0.5 * (lo + hi)
        below = law.sample(mid).s < starts
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    times = 0.5 * (lo + hi)
    times[0], times[-1] = 0.0, duration
    return np.asarray(np.maximum.accumulate(times))


#: The fastest law (:func:`loopkin.api.fitting.fit` asks it for its binding limits).
FASTEST = FastestLaw()
#: The speed laws by name (``speed_law``).
SPEED_LAWS: dict[str, SpeedLaw] = {"paper": PaperLaw(), "fastest": FASTEST}
