"""How fast, which corner, where to stand: :func:`fit`, :func:`compare` and :func:`place` over a request, by
:mod:`loopkin.feasibility`."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from loopkin.budget import Budget, current
from loopkin.errors import (
    InvalidInput,
    TooManySamples,
)
from loopkin.paths.polyline import plan_polyline

if TYPE_CHECKING:
    from loopkin.feasibility import Comparison, PlaceResult, RadiusSweep
    from loopkin.paths.plan import Plan
    from loopkin.robots import Arm
from loopkin.api.arms import ArmLoader, default_loader
from loopkin.api.requests import PlanRequest, SolveRequest
from loopkin.fit_grid import DEFAULT_JERK_IMPULSES, FIT_MIN_SAMPLES, FIT_SAMPLES
from loopkin.inputs import FloatArray, as_point, as_points, renamed_keyword
from loopkin.paper import PAPER_DELTA


def _fit_samples(fit_samples: int | None, max_samples: int | None) -> int:
    """``fit_samples`` of :func:`fit` and :func:`compare` (None: the default), checked; errors name
    ``fit_samples``."""
    value = FIT_SAMPLES if fit_samples is None else fit_samples
    if isinstance(value, bool) or not isinstance(value, int) or value < FIT_MIN_SAMPLES:
        raise InvalidInput("fit_samples", f"got {value!r}", f"a whole number of at least {FIT_MIN_SAMPLES}")
    if max_samples is not None and value > max_samples:
        raise TooManySamples("fit_samples", f"{value} samples along the path", f"at most {max_samples}")
    return value


def _request_arms(request: SolveRequest, load: ArmLoader) -> list[Arm]:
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
    :func:`loopkin.feasibility.fit`; ``load`` and ``arms`` as for :func:`compare`. The tool task (``ik``,
    ``orientation``, ``tool_rpy``) is checked on every arm before any fit runs. With ``request.speed`` naming the
    fastest law (:mod:`loopkin.api.speed`), each answer is a :class:`FastestFit`: ``cycle_time`` the time-optimal
    law's duration, ``binding`` where each limit is active (``fit_samples`` and ``jerk_impulses`` do not apply);
    else a :class:`~loopkin.feasibility.Fit` each.
    """
    from loopkin.feasibility import dry_run
    from loopkin.feasibility import fit as fit_arm

    grid = _fit_samples(fit_samples, max_samples)
    law = request.speed.law()
    arms = _request_arms(request, load) if arms is None else arms
    current(budget).check_fit(grid, [int(arm.model.nv) for arm in arms])
    trajectory = request.path.trajectory()
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    for arm in arms:
        dry_run(trajectory, arm, request.branch, **task)
    if law.name != "paper":
        return [fastest_fit(trajectory, arm, request, dt=law.dt(request.path.dt)) for arm in arms]
    return [fit_arm(trajectory, arm, request.branch, fit_samples=grid, jerk_impulses=jerk_impulses, **task)
            for arm in arms]  # fmt: skip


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
        return {"arm": self.arm, "speed_law": self.speed, "cycle_time": self.cycle_time, "feasible": self.feasible,
                "binding": list(self.binding), "utilisation": self.utilisation, "tool_speed_peak": self.tool_speed,
                "dt": self.dt}  # fmt: skip


def fastest_fit(trajectory: Plan, arm: Arm, request: SolveRequest, *, dt: float) -> FastestFit:
    """The fastest law of ``trajectory`` on ``arm`` (:meth:`loopkin.api.speed.FastestLaw.timed`), solved every
    ``dt`` [s] without the cross-checks to measure each limit's utilisation."""
    from loopkin.api.speed import FASTEST
    from loopkin.pipeline import solve_arm
    from loopkin.speedlaw import timed

    orientation = request.orientation_target()
    law = FASTEST.solve(trajectory, arm, request.speed, branch=request.branch, ik=request.ik, orientation=orientation)
    retimed = cast("Plan", timed(trajectory, law))  # answers every call solve_arm makes of a plan
    solution = solve_arm(retimed, retimed.sample(retimed.times(dt)), arm, request.branch, validate=False,
                         enforce_limits=False, ik=request.ik, orientation=orientation)  # fmt: skip
    m, limits = solution.motion, arm.limits
    values = {"velocity": m.qd, "acceleration": m.qdd, "effort": solution.tau}
    use: dict[str, dict[str, float | None]] = {}
    for j, joint in enumerate(arm.joint_names):
        use[joint] = {}
        for quantity, value in values.items():
            bound = float(limits.bounds(quantity)[1][j])
            use[joint][quantity] = float(np.max(np.abs(value[:, j])) / bound) if math.isfinite(bound) else None
    binding = tuple({"joint": a.joint, "quantity": a.quantity, "limit": a.limit,
                     "stretches": [list(st) for st in a.stretches]} for a in law.binding)  # fmt: skip
    speed = float(np.linalg.norm(solution.samples.velocity, axis=1).max())
    record = FASTEST.record(retimed, dt, request.speed) or {}
    return FastestFit(arm=arm.name, cycle_time=float(law.duration), binding=binding, utilisation=use,
                      tool_speed=speed, dt=dt, speed=record)  # fmt: skip


#: The most loop radii one radius sweep of :func:`compare` takes.
MAX_RADII = 100


@dataclass(frozen=True)
class LawComparison:
    """One strategy on one arm under both speed laws (``compare`` with ``speed_law="fastest"``):
    ``paper_cycle_time`` [s] the paper's law at the strategy's own fastest feasible constant speed (its
    :class:`~loopkin.feasibility.Fit`; None: no constant speed is feasible) and ``paper_binding`` the joint and
    limit that bind it; ``fastest`` the time-optimal law's :class:`FastestFit` of the same plan (None: not timed,
    ``skipped`` says why)."""

    strategy: str
    arm: str
    paper_cycle_time: float | None
    paper_binding: str
    fastest: FastestFit | None
    skipped: str | None = None

    @property
    def cycle_time(self) -> float | None:
        """The fastest law's cycle time [s] (None: not timed)."""
        return None if self.fastest is None else self.fastest.cycle_time

    @property
    def ratio(self) -> float | None:
        """The fastest law's cycle time over the paper's law's (None where either is missing)."""
        if self.fastest is None or self.paper_cycle_time is None:
            return None
        return self.fastest.cycle_time / self.paper_cycle_time

    def record(self) -> dict[str, Any]:
        """One entry of ``fastest_law`` in ``loopkin compare --speed-law fastest --json``: the strategy, the
        ``fit --speed-law fastest --json`` document of its plan (``cycle_time`` null where skipped), the paper's
        law's cycle time and binding beside it, and why it was skipped (null: timed)."""
        timed = (self.fastest.record() if self.fastest is not None else
                 {"arm": self.arm, "cycle_time": None, "feasible": None, "binding": []})  # fmt: skip
        return {"strategy": self.strategy, **timed, "paper_cycle_time": self.paper_cycle_time,
                "paper_binding": self.paper_binding, "ratio": self.ratio, "skipped": self.skipped}  # fmt: skip


@dataclass(frozen=True)
class CompareResult:
    """:func:`compare`'s answer: ``comparison`` (every strategy on every arm, at its fastest feasible speed and at
    the request's ``vmax``), ``sweeps`` (per arm, the loop's fastest speed and cycle time against its radius; empty
    unless asked for) and ``loop_radius`` [m], the radius of the loop compared (None: no loop was planned).
    With ``speed_law="fastest"``: ``speed`` the law and its options, ``laws`` every strategy and arm under both
    laws (:class:`LawComparison`); else None and empty (the document as before)."""

    comparison: Comparison
    sweeps: tuple[RadiusSweep, ...]
    loop_radius: float | None
    laws: tuple[LawComparison, ...] = ()
    speed: dict[str, Any] | None = None

    def record(self) -> dict[str, Any]:
        """The ``loopkin compare --json`` document (with the fastest law, ``speed_law`` and ``fastest_law`` too)."""
        out = {**self.comparison.record(), "radius_sweep": [s.record() for s in self.sweeps]}
        if self.speed is not None:
            out |= {"speed_law": self.speed, "fastest_law": [law.record() for law in self.laws]}
        return out


def corner_points(path: PlanRequest) -> list[FloatArray]:
    """The corner points of ``path``: B, M, E (each (3,) [m]) or its waypoints ((n, 3) [m], n ≥ 3), checked as
    planning checks them (finite, the right shape, within ±1e6 m), so that a malformed point is the same
    :class:`InvalidInput` on every front end and every command."""
    path.check()
    if path.waypoints is None:
        return [as_point(name, value) for name, value in (("B", path.B), ("M", path.M), ("E", path.E))]
    return list(as_points("waypoints", path.waypoints, min_count=3))


@renamed_keyword("samples", "fit_samples")
def compare(
    request: SolveRequest,
    *,
    strategies: Sequence[str] | None = None,
    radii: Sequence[float] | None = None,
    sweep: bool = False,
    fit_samples: int | None = None,
    jerk_impulses: str = DEFAULT_JERK_IMPULSES,
    max_samples: int | None = None,
    load: ArmLoader = default_loader,
    arms: Sequence[Arm] | None = None,
    budget: Budget | None = None,
) -> CompareResult:
    """``loopkin compare``: the corner ``strategies`` (default all of :data:`loopkin.feasibility.STRATEGIES`)
    through the request's corner points (B, M, E or its waypoints), on every arm of the request, each at its own
    fastest feasible speed and all at the request's ``vmax`` (:func:`loopkin.feasibility.compare`).

    The request's loop size (``delta`` or ``radius``), ``tolerance`` (blends), ``clothoid_length`` or ``jerk_max``
    (the clothoid loop) shape the strategies; its ``corners`` and ``transition`` are refused (each strategy is
    planned here). ``radii`` [m] (1 to :data:`MAX_RADII`, each > 0), or ``sweep`` for the default radii (9, from
    0.25 to 4 × the loop's, by factors of √2), add the loop's radius sweep per arm. ``fit_samples``,
    ``jerk_impulses`` and ``max_samples`` as for :func:`fit`; ``arms``: the request's arms, already loaded by a
    front end that checked them (else loaded here with ``load``, as :func:`solve` does).

    With ``request.speed`` naming the fastest law (:mod:`loopkin.api.speed`), each strategy on each arm is also
    timed by it (``laws``: :class:`LawComparison`, its :class:`FastestFit` exactly :func:`fit`'s of that plan)
    beside the paper's law at its fastest feasible speed; the rows and fits are as without it. Under
    ``corner_speed`` a strategy without a loop corner (blend, stop) is skipped with the reason in its record;
    when none compared has one, :class:`InvalidInput` naming ``corner_speed``.
    """
    from loopkin.feasibility import STRATEGIES, corner_plans, dry_run, radius_sweep
    from loopkin.feasibility import compare as compare_arms

    path = request.path
    if path.corners is not None:  # the one rule of every front end: each strategy is planned here
        raise InvalidInput("corners", "compare plans every strategy itself", "strategies instead",
                           related=("strategies",))  # fmt: skip
    if request.given_path.transition not in (None, "none"):  # one given; the arm's own (plan_defaults) is not used
        raise InvalidInput("transition", "compare plans every strategy itself", "strategies with clothoid_loop "
                           "instead", related=("strategies",))  # fmt: skip
    grid = _fit_samples(fit_samples, max_samples)
    law = request.speed.law()
    chosen = STRATEGIES if strategies is None else tuple(strategies)
    if not chosen:
        raise InvalidInput("strategies", "no strategy given", f"some of {', '.join(STRATEGIES)}")
    if radii is not None:
        values = tuple(radii)
        if not 1 <= len(values) <= MAX_RADII or not all(math.isfinite(r) and r > 0 for r in values):
            raise InvalidInput("radii", f"got {len(values)} values: {list(values)[:5]}",
                               f"1 to {MAX_RADII} radii, each a finite number > 0 [m]")  # fmt: skip
    arms = _request_arms(request, load) if arms is None else arms
    points = corner_points(path)
    delta = PAPER_DELTA if path.delta is None and path.radius is None else path.delta
    plans, missing = corner_plans(points, chosen, vmax=path.loop_speed, delta=delta, radius=path.radius,
                                  tolerance=path.tolerance, clothoid_length=path.clothoid_length,
                                  jerk_max=path.jerk_max)  # fmt: skip
    if not plans:  # nothing to compare: refuse with the planner's own words, as plan and solve do
        from dataclasses import replace

        replace(path, tolerance=None, transition=None, clothoid_length=None, jerk_max=None).trajectory()
        name, reason = next(iter(missing.items()))
        raise InvalidInput("strategies", f"none can be planned through these points ({name}: {reason})",
                           "strategies the points allow, or other points")  # fmt: skip
    skipped = _without_loop_corner(plans, request) if law.name != "paper" else {}
    current(budget).check_fit(grid, [int(arm.model.nv) for arm in arms], fits=len(plans))
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    if plans:
        for arm in arms:
            dry_run(next(iter(plans.values())), arm, request.branch, **task)
    comparison = compare_arms(plans, arms, np.asarray(points, dtype=float), common_speed=path.loop_speed,
                              branch=request.branch, fit_samples=grid, jerk_impulses=jerk_impulses, missing=missing,
                              **task)  # fmt: skip
    loop = plans.get("loop")
    loop_radius = None if loop is None else float(loop.corners[0].geometry["R"])
    sweeps: list[RadiusSweep] = []
    if sweep or radii is not None:
        if loop_radius is None:
            raise InvalidInput("radii", "the radius sweep varies the loop, and no loop was planned",
                               "strategies with loop")  # fmt: skip
        swept = tuple(radii) if radii is not None else tuple(loop_radius * 2.0 ** (k / 2) for k in range(-4, 5))
        sweeps = [radius_sweep(lambda R: plan_polyline(points, "loop", vmax=path.loop_speed, radius=R), arm, swept,
                               branch=request.branch, **task) for arm in arms]  # fmt: skip
    if law.name == "paper":
        return CompareResult(comparison, tuple(sweeps), loop_radius)
    dt = law.dt(path.dt)
    laws = _law_comparisons(plans, arms, comparison, request, dt=dt, skipped=skipped)
    speed = request.speed
    options = {"name": law.name, "dt": dt, "corner_speed": speed.corner_speed, "corner_hold": speed.corner_hold,
               "tool_speed_max": speed.tool_speed_max}  # fmt: skip
    return CompareResult(comparison, tuple(sweeps), loop_radius, laws, options)


def _without_loop_corner(plans: dict[str, Plan], request: SolveRequest) -> dict[str, str]:
    """With a ``corner_speed``, the strategies of ``plans`` that have no loop corner (a corner passed twice, as
    :func:`loopkin.speedlaw.held_stretches` finds them), each with why the fastest law skips it; refused
    (:class:`InvalidInput` naming ``corner_speed``) when no strategy compared has one."""
    if request.speed.corner_speed is None:
        return {}
    why = "no loop corner to pass at corner_speed (it applies at loop corners only)"
    skipped = {name: why for name, plan in plans.items() if not any(len(m.passages) == 2 for m in plan.marks)}
    if len(skipped) == len(plans):
        raise InvalidInput("corner_speed", f"none of the strategies compared ({', '.join(plans)}) has a loop corner",
                           "strategies with a loop corner (loop, clothoid_loop)", related=("strategies",))  # fmt: skip
    return skipped


def _law_comparisons(plans: dict[str, Plan], arms: Sequence[Arm], comparison: Comparison, request: SolveRequest, *,
                     dt: float, skipped: dict[str, str]) -> tuple[LawComparison, ...]:  # fmt: skip
    """Every strategy of ``plans`` on every arm that could follow it (a fit in ``comparison``) under the fastest
    law (:func:`fastest_fit`, sampled every ``dt`` [s]) beside the paper's law's fit; the ``skipped`` strategies
    (name → why) are not timed, nor is one whose law cannot be found (its error the reason). Bad input
    (:class:`InvalidInput`, e.g. a corner speed above what the limits allow at M) is raised."""
    from loopkin.errors import LoopkinError

    out: list[LawComparison] = []
    for arm in arms:
        for name, plan in plans.items():
            paper = comparison.fits.get((name, arm.name))
            if paper is None:  # the arm cannot follow this strategy: a row left out (comparison.missing says why)
                continue
            row = functools.partial(LawComparison, name, arm.name, paper.cycle_time if paper.feasible else None,
                                    f"{paper.binding.joint} {paper.binding.quantity}")  # fmt: skip
            if name in skipped:
                out.append(row(None, skipped[name]))
                continue
            try:
                out.append(row(fastest_fit(plan, arm, request, dt=dt)))
            except InvalidInput:
                raise
            except LoopkinError as error:
                out.append(row(None, str(error)))
    return tuple(out)


def place_evaluations(maxiter: int, popsize: int, dimensions: int = 4) -> int:
    """The objective calls a :func:`place` search of ``maxiter`` generations and ``popsize`` per dimension plans:
    the differential evolution's population over its first and ``maxiter`` further generations, and the local
    searches' budget (:func:`loopkin.feasibility.place`'s defaults). The final re-fits of the best points and of the
    default base come on top (the SCARA's default search: 559 made, 552 planned)."""
    return popsize * dimensions * (maxiter + 1) + 3 * 80


def place(
    request: SolveRequest,
    *,
    objective: str = "vmax",
    reach: float = 0.15,
    yaw_range: float = math.pi / 2,
    seed: int = 0,
    maxiter: int = 12,
    popsize: int = 6,
    max_evaluations: int | None = None,
) -> list[PlaceResult]:
    """``loopkin place``: for every arm of ``request``, the base (x, y, z within ``reach`` [m] of the request's
    ``base`` or the arm's default base, yaw within ``yaw_range`` [rad] of its yaw) that maximises ``objective``
    (``"vmax"``, the fastest feasible speed, or ``"manipulability"``), by :func:`loopkin.feasibility.place`
    (differential evolution of ``maxiter`` generations, ``popsize`` per dimension, seeded by ``seed``, then local
    searches). ``maxiter`` and ``popsize`` are whole numbers from 1 to 1000; a front end may cap the search's
    objective calls (:func:`place_evaluations`) at ``max_evaluations``. The tool task is checked first.
    """
    from loopkin.arms.registry import arm_from_spec
    from loopkin.feasibility import dry_run
    from loopkin.feasibility import place as place_arm

    for parameter, value, low, high in (("maxiter", maxiter, 1, 1000), ("popsize", popsize, 1, 1000),
                                        ("seed", seed, 0, 2**32 - 1)):  # fmt: skip
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise InvalidInput(parameter, f"got {value!r}", f"a whole number from {low} to {high}")
    if max_evaluations is not None and place_evaluations(maxiter, popsize) > max_evaluations:
        raise InvalidInput("maxiter", f"a search of up to {place_evaluations(maxiter, popsize)} fits (maxiter "
                           f"{maxiter}, popsize {popsize})", f"at most {max_evaluations}: (maxiter + 1) × popsize "
                           f"× 4 + 240 ≤ {max_evaluations}", related=("popsize",))  # fmt: skip
    names = request.check()
    base = request.base_pose()
    trajectory = request.path.trajectory()
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    entries = [request.arm_spec(name) for name in names]
    arms = [arm_from_spec(spec, base, limits=limits) for spec, limits in entries]
    for arm in arms:
        dry_run(trajectory, arm, request.branch, **task)
    return [place_arm(trajectory, spec, objective=objective, around=arm.base if base is not None else None,
                      reach=reach, yaw_range=yaw_range, branch=request.branch, limits=limits, seed=seed,
                      maxiter=maxiter, popsize=popsize, **task)
            for (spec, limits), arm in zip(entries, arms, strict=True)]  # fmt: skip
