"""Which corner: the corner strategies planned through the same points (:func:`corner_plans`) and compared on
each arm at its own fastest feasible speed and at a common speed (:func:`compare`, :class:`Metrics`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.feasibility.fit import check_jerk_impulses, fit
from loopkin.feasibility.fit_result import Fit, json_number
from loopkin.fit_grid import DEFAULT_JERK_IMPULSES, FIT_SAMPLES
from loopkin.geometry import polyline_distance
from loopkin.inputs import FloatArray, renamed_keyword
from loopkin.paths.plan import Plan
from loopkin.paths.strategies import compare_names, compare_variants
from loopkin.pipeline import joint_jerk, smooth_breaks, solve_arm
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.ik.tasks import Orientation

#: The corner strategies :func:`corner_plans` builds (issue 11's polylines), from the strategy registry
#: (:func:`loopkin.paths.strategies.compare_names`): the paper's loop, the loop with clothoid transitions
#: (continuous acceleration), a circular blend within a tolerance of the corner, an exact stop.
STRATEGIES = compare_names()


@renamed_keyword("v_max", "vmax")
def corner_plans(
    points: Any,
    strategies: Sequence[str],
    *,
    vmax: float,
    delta: float | None = None,
    radius: float | None = None,
    tolerance: float | None = None,
    clothoid_length: float | None = None,
    jerk_max: float | None = None,
) -> tuple[dict[str, Plan], dict[str, str]]:
    """The plans of ``strategies`` (:data:`STRATEGIES`) through ``points`` (K ≥ 3, (K, 3) [m]) at ``vmax`` [m/s]:
    loops of Δ ``delta`` or radius ``radius`` (with clothoids of ``clothoid_length`` or peak jerk ``jerk_max`` for
    ``clothoid_loop``), blends within ``tolerance`` of the corner; and the strategies that cannot be planned there,
    with the planner's reason (``v_max``: the old name of ``vmax``, deprecated)."""
    from loopkin.errors import LoopkinError
    from loopkin.paths.polyline import plan_polyline

    plans: dict[str, Plan] = {}
    missing: dict[str, str] = {}
    given: dict[str, float | None] = {
        "delta": delta,
        "radius": radius,
        "tolerance": tolerance,
        "clothoid_length": clothoid_length,
        "jerk_max": jerk_max,
    }
    variants = compare_variants()
    for name in strategies:
        if name not in variants:
            raise InvalidInput("strategies", f"unknown strategy {name!r}", ", ".join(variants))
        corner, variant = variants[name]
        keywords = {k: given[k] for k in variant.keywords}
        try:
            plans[name] = plan_polyline(points, corner.name, vmax=vmax, transition=variant.transition, **keywords)
        except LoopkinError as error:
            missing[name] = str(error)
    return plans, missing


#: Samples over a compared plan (at least :data:`COMPARE_PER_SEGMENT` on its shortest segment).
COMPARE_SAMPLES = 2000
COMPARE_PER_SEGMENT = 20
#: The tool passes through the corner point when it comes this close [m] (round-off of the plan is ~1e-16 m).
PASS_TOL = 1e-9


def _refine_extremum(plan: Plan, t: FloatArray, values: FloatArray, f: Any, sign: float) -> float:
    """The extremum of ``f(t)`` (a scalar function of time) near the sampled extremum of ``values`` (sign +1: min,
    -1: max), refined by bounded Brent between its neighbouring samples."""
    from scipy.optimize import minimize_scalar

    i = int(np.argmin(sign * values))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    best = float(values[i])
    if hi > lo:
        found = minimize_scalar(
            lambda x: sign * f(x), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * max(1.0, plan.duration)}
        )
        best = min(best, float(found.fun) * sign) if sign > 0 else max(best, float(found.fun) * sign)
    return best


@dataclass(frozen=True)
class Metrics:
    """One strategy on one arm at one speed ``v`` [m/s] (``speed``: "fastest" or "common").

    ``feasible``: within every limit (``violation`` names the first one left otherwise); ``cycle_time`` [s];
    ``corner_distance`` [m] the tool's closest approach to the corner point, ``passes_corner`` whether it passes
    through it (within :data:`PASS_TOL`); ``max_deviation`` [m] the largest distance from the sharp polyline;
    ``tool_acceleration`` / ``tool_jerk`` peaks [m/s², m/s³] between jumps; ``acceleration_jumps`` the largest jump
    of the tool acceleration [m/s²] (each an impulse in jerk) and ``jumps`` their number; per joint (name →)
    ``joint_acceleration``, ``joint_jerk`` peaks between jumps, ``joint_acceleration_jumps`` largest jump,
    ``torque`` peak [SI]; ``energy`` [J] = ∫ max(τ·q̇, 0) dt (motors never recover energy)."""

    arm: str
    strategy: str
    speed: str
    v: float
    feasible: bool
    violation: str
    cycle_time: float
    corner_distance: float
    passes_corner: bool
    max_deviation: float
    tool_acceleration: float
    tool_jerk: float
    acceleration_jumps: float
    jumps: int
    joint_acceleration: Mapping[str, float]
    joint_jerk: Mapping[str, float]
    joint_acceleration_jumps: Mapping[str, float]
    torque: Mapping[str, float]
    energy: float

    def record(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return {k: (json_number(v) if isinstance(v, float) else v) for k, v in out.items()}


def strategy_metrics(
    plan: Plan,
    arm: Arm,
    corner: Any,
    *,
    strategy: str,
    speed: str,
    branch: str | None = None,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> Metrics:
    """:class:`Metrics` of ``plan`` (at its own speed) on ``arm``; ``corner`` (K, 3) the sharp polyline [m]; ``ik``
    and ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`."""
    from loopkin.errors import JointLimitExceeded
    from loopkin.pipeline import check_limits

    corner = np.asarray(corner, dtype=float)
    duration = plan.duration
    dt = min(float(plan.shortest_segment) / COMPARE_PER_SEGMENT, duration / COMPARE_SAMPLES)
    samples = plan.sample_uniform(dt)
    t = samples.t
    solution = solve_arm(
        plan, samples, arm, branch, validate=False, enforce_limits=False, ik=ik, orientation=orientation
    )
    jerk = joint_jerk(plan, samples, arm, branch, ik=ik, orientation=orientation)
    violation = ""
    try:
        check_limits(solution, jerk if np.isfinite(arm.limits.jerk).any() else None)
    except JointLimitExceeded as error:
        violation = f"{error.joint} {error.quantity}" + (" impulse" if math.isinf(error.value) else "")
    M = corner[1:-1]

    def to_corner(x: float) -> float:
        p = plan.sample(np.array([x])).position
        return float(np.linalg.norm(p[:, None, :] - M[None], axis=2).min())

    def off_line(x: float) -> float:
        return float(polyline_distance(plan.sample(np.array([x])).position, corner)[0])

    near = np.linalg.norm(samples.position[:, None, :] - M[None], axis=2).min(axis=1)
    corner_distance = _refine_extremum(plan, t, near, to_corner, +1.0)
    # Brent stops at ~1.5e-8 relative in t (scipy's bounded method), ~1e-9 m here; a corner met exactly at a join
    # (the loop's M at t_M1 and t_M2) is found there instead.
    breaks = smooth_breaks(plan)
    corner_distance = min(
        corner_distance, float(np.linalg.norm(plan.sample(breaks).position[:, None, :] - M[None], axis=2).min())
    )
    deviation = _refine_extremum(plan, t, polyline_distance(samples.position, corner), off_line, -1.0)
    jump_times = np.asarray(plan.acceleration_jumps, dtype=float)
    side = 1e-9 * float(plan.shortest_segment)
    if jump_times.size:
        before, after = plan.sample(jump_times), plan.sample(np.minimum(jump_times + side, duration))
        tool_jumps = np.linalg.norm(after.acceleration - before.acceleration, axis=1)
    else:
        tool_jumps = np.zeros(0)
    names = arm.limits.names
    m = solution.motion
    power = np.maximum(np.einsum("nj,nj->n", solution.tau, m.qd), 0.0)
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))

    def per_joint(values: FloatArray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, values, strict=True)}

    return Metrics(
        arm=arm.name,
        strategy=strategy,
        speed=speed,
        v=float(plan.v_max),
        feasible=not violation,
        violation=violation,
        cycle_time=duration,
        corner_distance=corner_distance,
        passes_corner=corner_distance <= PASS_TOL,
        max_deviation=deviation,
        tool_acceleration=float(np.linalg.norm(samples.acceleration, axis=1).max()),
        tool_jerk=float(np.linalg.norm(samples.jerk, axis=1).max()),
        acceleration_jumps=float(tool_jumps.max()) if tool_jumps.size else 0.0,
        jumps=int((tool_jumps > 1e-9 * max(1.0, float(np.abs(samples.acceleration).max()))).sum()),
        joint_acceleration=per_joint(np.abs(m.qdd).max(axis=0)),
        joint_jerk=per_joint(np.abs(jerk.jerk).max(axis=0)),
        joint_acceleration_jumps=per_joint(np.abs(jerk.jumps).max(axis=0) if jerk.jumps.size else np.zeros(len(names))),
        torque=per_joint(np.abs(solution.tau).max(axis=0)),
        energy=energy,
    )


@dataclass(frozen=True)
class Comparison:
    """Every strategy on every arm at its own fastest feasible speed (``fits``, ``fastest``) and at the common
    speed ``common_speed`` [m/s] (``common``); ``missing`` strategies that could not be planned, with why."""

    common_speed: float
    fits: Mapping[tuple[str, str], Fit]
    fastest: tuple[Metrics, ...]
    common: tuple[Metrics, ...]
    missing: Mapping[str, str]

    @property
    def rows(self) -> tuple[Metrics, ...]:
        return self.fastest + self.common

    def record(self) -> dict[str, Any]:
        """The ``loopkin compare --json`` document."""
        return {
            "common_speed": self.common_speed,
            "rows": [r.record() for r in self.rows],
            "fits": [{"strategy": s, **f.record()} for (s, _), f in self.fits.items()],
            "missing": dict(self.missing),
        }


@renamed_keyword("samples", "fit_samples")
def compare(
    plans: Mapping[str, Plan],
    arms: Sequence[Arm],
    corner: Any,
    *,
    common_speed: float,
    branch: str | None = None,
    fit_samples: int = FIT_SAMPLES,
    jerk_impulses: str = DEFAULT_JERK_IMPULSES,
    missing: Mapping[str, str] | None = None,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> Comparison:
    """Compare the corner strategies ``plans`` (name → a plan of that strategy at any speed) on ``arms``: each at
    its own fastest feasible speed (:func:`fit`) and all at ``common_speed`` [m/s]; ``corner`` (K, 3) is the sharp
    polyline [m] the deviations are measured from; ``fit_samples`` the grid of each fit (``samples``: its old name,
    deprecated); ``ik`` and ``orientation`` as for :func:`~loopkin.pipeline.solve_arm`."""
    from loopkin.errors import LoopkinError

    check_jerk_impulses(jerk_impulses)  # here: a fit's bad input would be a row left out below
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    fits: dict[tuple[str, str], Fit] = {}
    fastest: list[Metrics] = []
    common: list[Metrics] = []
    left_out = dict(missing or {})
    for arm in arms:
        for name, plan in plans.items():
            try:  # an arm that cannot follow a strategy (unreachable, singular, branch lost) is a row left out
                result = fit(plan, arm, branch, fit_samples=fit_samples, jerk_impulses=jerk_impulses, **task)
                row = strategy_metrics(
                    plan.with_vmax(common_speed), arm, corner, strategy=name, speed="common", branch=branch, **task
                )
            except LoopkinError as error:
                left_out[f"{name} on {arm.name}"] = str(error)
                continue
            fits[(name, arm.name)] = result
            common.append(row)
            if result.feasible:
                fastest.append(
                    strategy_metrics(
                        plan.with_vmax(result.v_max), arm, corner, strategy=name, speed="fastest", branch=branch, **task
                    )
                )
    return Comparison(common_speed, fits, tuple(fastest), tuple(common), left_out)
