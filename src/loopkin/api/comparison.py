"""Which corner: :func:`compare` over a request (:func:`loopkin.feasibility.compare`, the loop's radius sweep, and
with ``speed_law="fastest"`` every strategy under both laws, :class:`LawComparison`), its answer
(:class:`CompareResult`) and the corner points it plans through (:func:`corner_points`)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.api.arms import ArmLoader, default_loader
from loopkin.api.fitting import FastestFit, checked_fit_samples, fastest_fit, request_arms
from loopkin.api.requests import PlanRequest, SolveRequest
from loopkin.budget import Budget, current
from loopkin.errors import InvalidInput
from loopkin.fit_grid import DEFAULT_JERK_IMPULSES
from loopkin.inputs import FloatArray, as_point, as_points, renamed_keyword
from loopkin.paper import PAPER_DELTA
from loopkin.paths.polyline import plan_polyline

if TYPE_CHECKING:
    from loopkin.feasibility import Comparison, RadiusSweep
    from loopkin.paths.plan import Plan
    from loopkin.robots import Arm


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
        timed = (
            self.fastest.record()
            if self.fastest is not None
            else {"arm": self.arm, "cycle_time": None, "feasible": None, "binding": []}
        )
        return {
            "strategy": self.strategy,
            **timed,
            "paper_cycle_time": self.paper_cycle_time,
            "paper_binding": self.paper_binding,
            "ratio": self.ratio,
            "skipped": self.skipped,
        }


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
    ``jerk_impulses`` and ``max_samples`` as for :func:`~loopkin.api.fitting.fit`; ``arms``: the request's arms,
    already loaded by a front end that checked them (else loaded here with ``load``, as
    :func:`~loopkin.api.solve.solve` does).

    With ``request.speed`` naming the fastest law (:mod:`loopkin.api.speed`), each strategy on each arm is also
    timed by it (``laws``: :class:`LawComparison`, its :class:`FastestFit` exactly
    :func:`~loopkin.api.fitting.fit`'s of that plan) beside the paper's law at its fastest feasible speed; the rows
    and fits are as without it. Under
    ``corner_speed`` a strategy without a loop corner (blend, stop) is skipped with the reason in its record;
    when none compared has one, :class:`InvalidInput` naming ``corner_speed``.
    """
    from loopkin.feasibility import STRATEGIES, corner_plans, dry_run, radius_sweep
    from loopkin.feasibility import compare as compare_arms

    path = request.path
    if path.corners is not None:  # the one rule of every front end: each strategy is planned here
        raise InvalidInput(
            "corners", "compare plans every strategy itself", "strategies instead", related=("strategies",)
        )
    if request.given_path.transition not in (None, "none"):  # one given; the arm's own (plan_defaults) is not used
        raise InvalidInput(
            "transition",
            "compare plans every strategy itself",
            "strategies with clothoid_loop instead",
            related=("strategies",),
        )
    grid = checked_fit_samples(fit_samples, max_samples)
    law = request.speed.law()
    chosen = STRATEGIES if strategies is None else tuple(strategies)
    if not chosen:
        raise InvalidInput("strategies", "no strategy given", f"some of {', '.join(STRATEGIES)}")
    if radii is not None:
        values = tuple(radii)
        if not 1 <= len(values) <= MAX_RADII or not all(math.isfinite(r) and r > 0 for r in values):
            raise InvalidInput(
                "radii",
                f"got {len(values)} values: {list(values)[:5]}",
                f"1 to {MAX_RADII} radii, each a finite number > 0 [m]",
            )
    arms = request_arms(request, load) if arms is None else arms
    points = corner_points(path)
    delta = PAPER_DELTA if path.delta is None and path.radius is None else path.delta
    plans, missing = corner_plans(
        points,
        chosen,
        vmax=path.loop_speed,
        delta=delta,
        radius=path.radius,
        tolerance=path.tolerance,
        clothoid_length=path.clothoid_length,
        jerk_max=path.jerk_max,
    )
    if not plans:  # nothing to compare: refuse with the planner's own words, as plan and solve do
        from dataclasses import replace

        replace(path, tolerance=None, transition=None, clothoid_length=None, jerk_max=None).trajectory()
        name, reason = next(iter(missing.items()))
        raise InvalidInput(
            "strategies",
            f"none can be planned through these points ({name}: {reason})",
            "strategies the points allow, or other points",
        )
    skipped = _without_loop_corner(plans, request) if law.name != "paper" else {}
    current(budget).check_fit(grid, [int(arm.model.nv) for arm in arms], fits=len(plans))
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    if plans:
        for arm in arms:
            dry_run(next(iter(plans.values())), arm, request.branch, **task)
    comparison = compare_arms(
        plans,
        arms,
        np.asarray(points, dtype=float),
        common_speed=path.loop_speed,
        branch=request.branch,
        fit_samples=grid,
        jerk_impulses=jerk_impulses,
        missing=missing,
        **task,
    )
    loop = plans.get("loop")
    loop_radius = None if loop is None else float(loop.corners[0].geometry["R"])
    sweeps: list[RadiusSweep] = []
    if sweep or radii is not None:
        if loop_radius is None:
            raise InvalidInput(
                "radii", "the radius sweep varies the loop, and no loop was planned", "strategies with loop"
            )
        swept = tuple(radii) if radii is not None else tuple(loop_radius * 2.0 ** (k / 2) for k in range(-4, 5))
        sweeps = [
            radius_sweep(
                lambda R: plan_polyline(points, "loop", vmax=path.loop_speed, radius=R),
                arm,
                swept,
                branch=request.branch,
                **task,
            )
            for arm in arms
        ]
    if law.name == "paper":
        return CompareResult(comparison, tuple(sweeps), loop_radius)
    dt = law.dt(path.dt)
    laws = _law_comparisons(plans, arms, comparison, request, dt=dt, skipped=skipped)
    speed = request.speed
    options = {
        "name": law.name,
        "dt": dt,
        "corner_speed": speed.corner_speed,
        "corner_hold": speed.corner_hold,
        "tool_speed_max": speed.tool_speed_max,
    }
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
        raise InvalidInput(
            "corner_speed",
            f"none of the strategies compared ({', '.join(plans)}) has a loop corner",
            "strategies with a loop corner (loop, clothoid_loop)",
            related=("strategies",),
        )
    return skipped


def _law_comparisons(
    plans: dict[str, Plan],
    arms: Sequence[Arm],
    comparison: Comparison,
    request: SolveRequest,
    *,
    dt: float,
    skipped: dict[str, str],
) -> tuple[LawComparison, ...]:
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
            row = functools.partial(
                LawComparison,
                name,
                arm.name,
                paper.cycle_time if paper.feasible else None,
                f"{paper.binding.joint} {paper.binding.quantity}",
            )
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
