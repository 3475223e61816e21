"""How fast: :func:`fit` over a request (:func:`loopkin.feasibility.fit`, or the fastest law's :func:`fastest_fit`
with ``speed_law="fastest"``), and the two rules :func:`~loopkin.api.comparison.compare` shares with it: the fit
grid (:func:`checked_fit_samples`) and the request's arms (:func:`request_arms`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from loopkin.api.arms import ArmLoader, default_loader
from loopkin.api.requests import SolveRequest
from loopkin.budget import Budget, current
from loopkin.errors import InvalidInput, TooManySamples
from loopkin.fit_grid import DEFAULT_JERK_IMPULSES, FIT_MIN_SAMPLES, FIT_SAMPLES
from loopkin.inputs import renamed_keyword

if TYPE_CHECKING:
    from loopkin.paths.plan import Plan
    from loopkin.robots import Arm


def checked_fit_samples(fit_samples: int | None, max_samples: int | None) -> int:
    """``fit_samples`` of :func:`fit` and :func:`~loopkin.api.comparison.compare` (None: the default), checked;
    errors name ``fit_samples``."""
    value = FIT_SAMPLES if fit_samples is None else fit_samples
    if isinstance(value, bool) or not isinstance(value, int) or value < FIT_MIN_SAMPLES:
        raise InvalidInput("fit_samples", f"got {value!r}", f"a whole number of at least {FIT_MIN_SAMPLES}")
    if max_samples is not None and value > max_samples:
        raise TooManySamples("fit_samples", f"{value} samples along the path", f"at most {max_samples}")
    return value


def request_arms(request: SolveRequest, load: ArmLoader) -> list[Arm]:
    """Every arm of ``request`` (:meth:`SolveRequest.check` first) on its base, by ``load`` unless the request
    customises them (then :meth:`SolveRequest.load_arm`)."""
    names = request.check()
    base = request.base_pose()
    loader = request.load_arm if request.customised else load
    return [loader(name, base) for name in names]


@renamed_keyword("samples", "fit_samples")
def fit(
    request: SolveRequest,
    *,
    fit_samples: int | None = None,
    jerk_impulses: str = DEFAULT_JERK_IMPULSES,
    max_samples: int | None = None,
    load: ArmLoader = default_loader,
    arms: Sequence[Arm] | None = None,
    budget: Budget | None = None,
) -> list[Any]:
    """``loopkin fit``: the fastest feasible speed of every arm of ``request`` along its path (its ``vmax`` does
    not matter: the geometry does), with which joint and limit bind it (:func:`loopkin.feasibility.fit`).

    ``fit_samples``: the grid along the path for the closed-form bounds (default
    :data:`loopkin.fit_grid.FIT_SAMPLES`; ≥ :data:`~loopkin.fit_grid.FIT_MIN_SAMPLES`; at most
    ``max_samples`` where a front end caps it, beyond that :class:`TooManySamples`; ``samples``: its old name,
    deprecated); ``jerk_impulses`` as for
    :func:`loopkin.feasibility.fit`; ``load`` and ``arms`` as for
    :func:`~loopkin.api.comparison.compare`. The tool task (``ik``,
    ``orientation``, ``tool_rpy``) is checked on every arm before any fit runs. With ``request.speed`` naming the
    fastest law (:mod:`loopkin.api.speed`), each answer is a :class:`FastestFit`: ``cycle_time`` the time-optimal
    law's duration, ``binding`` where each limit is active (``fit_samples`` and ``jerk_impulses`` do not apply);
    else a :class:`~loopkin.feasibility.Fit` each.
    """
    from loopkin.feasibility import dry_run
    from loopkin.feasibility import fit as fit_arm

    grid = checked_fit_samples(fit_samples, max_samples)
    law = request.speed.law()
    arms = request_arms(request, load) if arms is None else arms
    current(budget).check_fit(grid, [int(arm.model.nv) for arm in arms])
    trajectory = request.path.trajectory()
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    for arm in arms:
        dry_run(trajectory, arm, request.branch, **task)
    if law.name != "paper":
        return [fastest_fit(trajectory, arm, request, dt=law.dt(request.path.dt)) for arm in arms]
    return [
        fit_arm(trajectory, arm, request.branch, fit_samples=grid, jerk_impulses=jerk_impulses, **task) for arm in arms
    ]


@dataclass(frozen=True)
class FastestFit:
    """:func:`fit` under ``speed_law="fastest"``: ``cycle_time`` [s] the time-optimal law's duration (the optimum
    under the limits), ``binding`` the limits active somewhere (each with the arc-length stretches [m] where it is),
    ``utilisation`` joint → quantity → peak / limit of the solved motion sampled every ``dt`` [s] (None where not
    limited), ``tool_speed`` [m/s] its peak tool speed; ``speed`` the law's options."""

    arm: str
    cycle_time: float
    binding: tuple[dict[str, Any], ...]
    utilisation: dict[str, dict[str, float | None]]
    tool_speed: float
    dt: float
    speed: dict[str, Any]
    feasible: bool = True

    def record(self) -> dict[str, Any]:
        """The ``loopkin fit --speed-law fastest --json`` document (SI units)."""
        return {
            "arm": self.arm,
            "speed_law": self.speed,
            "cycle_time": self.cycle_time,
            "feasible": self.feasible,
            "binding": list(self.binding),
            "utilisation": self.utilisation,
            "tool_speed_peak": self.tool_speed,
            "dt": self.dt,
        }


def fastest_fit(trajectory: Plan, arm: Arm, request: SolveRequest, *, dt: float) -> FastestFit:
    """The fastest law of ``trajectory`` on ``arm`` (:meth:`loopkin.api.speed.FastestLaw.timed`), solved every
    ``dt`` [s] without the cross-checks to measure each limit's utilisation."""
    from loopkin.api.speed import FASTEST
    from loopkin.pipeline import solve_arm
    from loopkin.speedlaw import timed

    orientation = request.orientation_target()
    law = FASTEST.solve(trajectory, arm, request.speed, branch=request.branch, ik=request.ik, orientation=orientation)
    retimed = cast("Plan", timed(trajectory, law))  # answers every call solve_arm makes of a plan
    solution = solve_arm(
        retimed,
        retimed.sample(retimed.times(dt)),
        arm,
        request.branch,
        validate=False,
        enforce_limits=False,
        ik=request.ik,
        orientation=orientation,
    )
    m, limits = solution.motion, arm.limits
    values = {"velocity": m.qd, "acceleration": m.qdd, "effort": solution.tau}
    use: dict[str, dict[str, float | None]] = {}
    for j, joint in enumerate(arm.joint_names):
        use[joint] = {}
        for quantity, value in values.items():
            bound = float(limits.bounds(quantity)[1][j])
            use[joint][quantity] = float(np.max(np.abs(value[:, j])) / bound) if math.isfinite(bound) else None
    binding = tuple(
        {"joint": a.joint, "quantity": a.quantity, "limit": a.limit, "stretches": [list(st) for st in a.stretches]}
        for a in law.binding
    )
    speed = float(np.linalg.norm(solution.samples.velocity, axis=1).max())
    record = FASTEST.record(retimed, dt, request.speed) or {}
    return FastestFit(
        arm=arm.name,
        cycle_time=float(law.duration),
        binding=binding,
        utilisation=use,
        tool_speed=speed,
        dt=dt,
        speed=record,
    )
