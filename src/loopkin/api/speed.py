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

    def dt(self, dt: float) -> float:
        """The sample period [s] this law is solved at when ``dt`` [s] is asked for."""

    def timed(self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None,
              **task: Any) -> Plan:  # fmt: skip
        """``plan`` timed for ``arm`` (``task``: ``branch``, ``ik``, ``orientation`` as for ``solve_arm``): a plan,
        or an object that answers every call ``solve_arm`` makes of one (:class:`loopkin.speedlaw.TimedPlan`)."""

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        """What the JSON of ``solve`` adds under ``speed_law`` (None: nothing, the output as before)."""


@dataclass(frozen=True)
class PaperLaw:
    """The paper's law: the plan as planned (7th-degree ramps, constant ``vmax`` wherever the tool moves)."""

    name: str = "paper"

    def check(self, request: SpeedRequest) -> None:
        for name in FASTEST_ONLY:
            if getattr(request, name) is not None:
                raise InvalidInput(name, "the paper's law moves at vmax everywhere", f"{name} with speed_law fastest",
                                   related=("speed_law",))  # fmt: skip

    def dt(self, dt: float) -> float:
        return dt

    def timed(self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None,
              **task: Any) -> Plan:  # fmt: skip
        return plan

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        return None


@dataclass(frozen=True)
class FastestLaw:
    """The time-optimal law under the arm's limits (module docstring)."""

    name: str = "fastest"

    def check(self, request: SpeedRequest) -> None:
        if request.corner_hold is not None and request.corner_speed is None:
            raise InvalidInput("corner_hold", "given without corner_speed", "corner_speed V with corner_hold D",
                               related=("corner_speed",))  # fmt: skip

    def dt(self, dt: float) -> float:
        return min(dt, FASTEST_DT)

    def solve(self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None,
              **task: Any) -> NodeLaw | SmoothLaw:  # fmt: skip
        """The law of ``plan`` for ``arm``: jerk-limited where ``limits`` (default the arm's) has a jerk limit."""
        from loopkin.speedlaw import fastest, fastest_jerk

        table = arm.limits if limits is None else limits
        if np.isfinite(table.jerk).any():
            for name in FASTEST_ONLY:
                if getattr(request, name) is not None:
                    raise InvalidInput(name, f"{arm.name}'s limits have jerk limits, and the jerk-limited law does "
                                       "not take it yet", f"{name} on an arm without jerk limits")  # fmt: skip
            return fastest_jerk(plan, arm, limits=table, **task)
        return fastest(plan, arm, limits=table, tool_speed_max=request.tool_speed_max,
                       tool_acc_max=request.tool_acc_max, corner_speed=request.corner_speed,
                       corner_hold=request.corner_hold, **task)  # fmt: skip

    def retime(self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None,
               **task: Any) -> TimedPlan:  # fmt: skip
        """``plan`` timed by :meth:`solve`'s law."""
        from loopkin.speedlaw import timed

        return timed(plan, self.solve(plan, arm, request, limits=limits, **task))

    def timed(self, plan: Plan, arm: Arm, request: SpeedRequest, *, limits: JointLimits | None = None,
              **task: Any) -> Plan:  # fmt: skip
        # A TimedPlan answers every call solve_arm and the cross-checks make of a Plan (loopkin.speedlaw.timed).
        return cast("Plan", self.retime(plan, arm, request, limits=limits, **task))

    def record(self, plan: Plan, dt: float, request: SpeedRequest) -> dict[str, Any] | None:
        record = {"name": self.name, "dt": dt, "duration": plan.duration, "corner_speed": request.corner_speed,
                  "corner_hold": request.corner_hold, "tool_speed_max": request.tool_speed_max}  # fmt: skip
        if request.tool_acc_max is not None:  # only when given: every earlier answer stays as it was
            record["tool_acc_max"] = request.tool_acc_max
        return record


#: The fastest law (:func:`loopkin.api.feasibility.fit` asks it for its binding limits).
FASTEST = FastestLaw()
#: The speed laws by name (``speed_law``).
SPEED_LAWS: dict[str, SpeedLaw] = {"paper": PaperLaw(), "fastest": FASTEST}
