"""Where to stand: :func:`place` over a request (:func:`loopkin.feasibility.place`), and the objective calls a
search of a given size plans (:func:`place_evaluations`, what a front end caps)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from loopkin.api.requests import SolveRequest
from loopkin.errors import InvalidInput

if TYPE_CHECKING:
    from loopkin.feasibility import PlaceResult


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

    for parameter, value, low, high in (
        ("maxiter", maxiter, 1, 1000),
        ("popsize", popsize, 1, 1000),
        ("seed", seed, 0, 2**32 - 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise InvalidInput(parameter, f"got {value!r}", f"a whole number from {low} to {high}")
    if max_evaluations is not None and place_evaluations(maxiter, popsize) > max_evaluations:
        raise InvalidInput(
            "maxiter",
            f"a search of up to {place_evaluations(maxiter, popsize)} fits (maxiter {maxiter}, popsize {popsize})",
            f"at most {max_evaluations}: (maxiter + 1) × popsize × 4 + 240 ≤ {max_evaluations}",
            related=("popsize",),
        )
    names = request.check()
    base = request.base_pose()
    trajectory = request.path.trajectory()
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    entries = [request.arm_spec(name) for name in names]
    arms = [arm_from_spec(spec, base, limits=limits) for spec, limits in entries]
    for arm in arms:
        dry_run(trajectory, arm, request.branch, **task)
    return [
        place_arm(
            trajectory,
            spec,
            objective=objective,
            around=arm.base if base is not None else None,
            reach=reach,
            yaw_range=yaw_range,
            branch=request.branch,
            limits=limits,
            seed=seed,
            maxiter=maxiter,
            popsize=popsize,
            **task,
        )
        for (spec, limits), arm in zip(entries, arms, strict=True)
    ]
