"""The demo's computations that its output only draws: the "how fast / which corner" section's fits, base
placements, corner strategies compared, loop radius swept and both speed laws along the path
(:func:`feasibility_report`, :func:`law_profiles`), with the demo's small budgets."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from loopkin import api
from loopkin.feasibility import STRATEGIES, Fit, compare, corner_plans, place, radius_sweep
from loopkin.feasibility.report import FeasibilityReport, LawProfile
from loopkin.paths.plan import Plan
from loopkin.paths.polyline import plan_polyline
from loopkin.robots import Arm

#: The demo's budgets: fewer samples and a smaller search than the commands' defaults, so the demo stays quick; the
#: section says so and names the commands that run the full ones.
DEMO_SAMPLES = 500
DEMO_RADII = (0.25, 0.5, 1.0, 2.0, 4.0)  # × the plan's loop radius
DEMO_PLACE = "popsize 3, 4 generations, 2 local searches of 30 evaluations, 200 samples"
#: Samples of each speed law along the path for the demo's figure of both laws.
LAW_SAMPLES = 1500


def feasibility_report(request: api.SolveRequest, result: api.SolveResult) -> FeasibilityReport:
    """Fit, place and compare on the corner of ``result`` (``request`` solved) for the arms that followed it.

    Parameters
    ----------
    request : api.SolveRequest
        The demo's request (its path; the arms' tool task).
    result : api.SolveResult
        ``api.solve(request)``: its plan and the arms that could follow it (at least one).

    Returns
    -------
    FeasibilityReport
        Per arm the fastest feasible speed (:func:`loopkin.api.fit`, :data:`DEMO_SAMPLES` samples) and the best base
        (:func:`loopkin.feasibility.place` with the budget :data:`DEMO_PLACE`); every strategy of
        :data:`loopkin.feasibility.STRATEGIES` through the plan's waypoints compared at its fastest speed and at
        the plan's ``v_max`` [m/s]; for a 3-point corner with a loop, the loop's radius swept over
        :data:`DEMO_RADII` × its radius [m].

    Raises
    ------
    LoopkinError
        As :func:`loopkin.api.fit` and :func:`loopkin.feasibility.place` raise (a strategy that cannot be planned
        or an arm that cannot follow one is a row left out of the comparison, not an error).

    Examples
    --------
    >>> from loopkin import api
    >>> request = api.SolveRequest(path=api.PlanRequest())  # doctest: +SKIP
    >>> report = feasibility_report(request, api.solve(request))  # doctest: +SKIP
    >>> sorted(report.record())  # doctest: +SKIP
    ['compare', 'fit', 'place', 'radius_sweep']
    """
    plan = result.trajectory
    arms = [s.arm for s in result.solutions]
    points = plan.waypoints
    delta = plan.loop_delta
    plans, missing = corner_plans(points, STRATEGIES, vmax=plan.v_max, delta=delta)
    fits = api.fit(request, fit_samples=DEMO_SAMPLES, arms=arms)  # the arms solved the plan already
    placements = [
        place(plan, arm.name, popsize=3, maxiter=4, starts=2, local_evaluations=30, fit_samples=200) for arm in arms
    ]
    comparison = compare(plans, arms, points, common_speed=plan.v_max, fit_samples=DEMO_SAMPLES, missing=missing)
    sweeps = []
    radius = None
    loop = plans.get("loop")
    if loop is not None and len(points) == 3:
        radius = float(loop.corners[0].geometry["R"])
        sweeps = [
            radius_sweep(
                lambda R: plan_polyline(points, "loop", vmax=plan.v_max, radius=R),
                arm,
                [radius * k for k in DEMO_RADII],
                fit_samples=DEMO_SAMPLES,
            )
            for arm in arms
        ]
    laws = law_profiles(request, plan, arms, fits)
    return FeasibilityReport(
        tuple(fits), tuple(placements), comparison, tuple(sweeps), radius, plan.v_max, DEMO_PLACE, laws
    )


def law_profiles(
    request: api.SolveRequest, plan: Plan, arms: Sequence[Arm], fits: Sequence[Fit], samples: int = LAW_SAMPLES
) -> tuple[LawProfile, ...]:
    """Per arm, the tool speed along ``plan`` under the paper's law at the arm's fastest feasible constant speed
    (``fits``, one per arm: :func:`loopkin.api.fit` of ``request``) and under the fastest law
    (:meth:`loopkin.api.speed.FastestLaw.solve`: time-optimal under the arm's limits, jerk-limited where they have
    jerk limits), each at ``samples`` uniform times; the tool speed is |v| of the samples the plan's geometry
    gives at those times, the distance along the path the samples' own. The arms' tool task is ``request``'s."""
    from loopkin.api.speed import FASTEST, SpeedRequest
    from loopkin.speedlaw import cartesian

    task = {"branch": request.branch, "ik": request.ik, "orientation": request.orientation_target()}
    out: list[LawProfile] = []
    for arm, fit in zip(arms, fits, strict=True):
        law = FASTEST.solve(plan, arm, SpeedRequest(speed_law="fastest"), **task)
        t = np.linspace(0.0, law.duration, samples)
        timed = cartesian(plan, law, t)
        paper_distance = paper_speed = None
        paper_at: float | None = None
        if fit.feasible:
            paper = plan.with_vmax(fit.v_max)
            at = paper.sample(np.linspace(0.0, paper.duration, samples))
            paper_distance, paper_speed = at.distance, np.linalg.norm(at.velocity, axis=1)
            paper_at = float(paper.sample(np.array([fit.binding.t])).distance[0])
        out.append(
            LawProfile(
                arm=arm.name,
                paper_v=fit.v_max if fit.feasible else None,
                paper_cycle_time=fit.cycle_time if fit.feasible else None,
                paper_binding=f"{fit.binding.joint} {fit.binding.quantity}",
                paper_binding_distance=paper_at,
                paper_distance=paper_distance,
                paper_speed=paper_speed,
                cycle_time=float(law.duration),
                t=t,
                distance=timed.distance,
                speed=np.linalg.norm(timed.velocity, axis=1),
                binding=tuple(a.record() for a in law.binding),
            )
        )
    return tuple(out)
