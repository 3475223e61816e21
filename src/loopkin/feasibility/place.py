"""Where to put the arm: the base placement that maximises the fastest feasible speed or the smallest
manipulability along the path (:func:`place`), by differential evolution and local searches over a box."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.feasibility.fit import fit
from loopkin.feasibility.fit_result import Fit, json_number
from loopkin.feasibility.motion import fit_times, unit_motion
from loopkin.fit_grid import FIT_SAMPLES
from loopkin.inputs import FloatArray, renamed_keyword
from loopkin.paths.plan import Plan
from loopkin.robots import Arm

if TYPE_CHECKING:
    from loopkin.arms.base import ArmSpec
    from loopkin.ik.tasks import Orientation

#: Placements whose position Jacobian's condition number exceeds this anywhere along the path count as singular
#: (objective 0): near a singularity joint speeds blow up and the IK branch is ill-defined.
PLACE_CONDITION_LIMIT = 100.0
#: Samples of the fit inside the search (the best placements are re-fitted with :data:`FIT_SAMPLES` and refinement).
PLACE_SAMPLES = 300
OBJECTIVES = ("vmax", "manipulability")


@dataclass(frozen=True)
class Placement:
    """One base placement: ``xyz`` (3,) [m] and ``yaw`` [rad] (world_from_base = translation · Rz(yaw));
    ``score`` the objective (v_max [m/s] or the smallest manipulability |det J| [m³ or m³/rad…] along the path;
    0 where the path is unreachable, singular or outside the position limits); ``fit`` the full fit at it (None
    when not computed); ``reason`` why the score is 0, if it is."""

    xyz: FloatArray
    yaw: float
    score: float
    fit: Fit | None = None
    min_manipulability: float = math.nan
    reason: str = ""
    at_edge: tuple[str, ...] = ()

    @property
    def option(self) -> str:
        """The ``--base`` value of this placement."""
        return ",".join(f"{x:.6g}" for x in [*self.xyz, self.yaw])

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "xyz": self.xyz.tolist(),
            "yaw": self.yaw,
            "option": self.option,
            "score": self.score,
            "min_manipulability": json_number(self.min_manipulability),
        }
        if self.fit is not None:
            out["fit"] = self.fit.record()
        if self.reason:
            out["reason"] = self.reason
        if self.at_edge:
            out["at_edge"] = list(self.at_edge)
        return out


@dataclass(frozen=True)
class PlaceResult:
    """What :func:`place` found for ``arm``: ``best`` placements (best first, each re-fitted in full), ``default``
    the arm's default base scored the same way; ``starts`` the local searches' end points (best first) and
    ``agreeing`` how many of them reached the best score to 1e-3 relative — the evidence that it is the best the
    search box holds (a best placement ``at_edge`` of the box says a larger box may hold a better one); ``bounds``
    (4, 2) the box searched (x, y, z [m], yaw [rad]); ``evaluations`` objective calls."""

    arm: str
    objective: str
    best: tuple[Placement, ...]
    default: Placement
    starts: tuple[Placement, ...]
    agreeing: int
    bounds: FloatArray
    evaluations: int

    @property
    def improved(self) -> bool:
        """Whether the best placement beats the default base (by more than 1e-6 relative)."""
        return self.best[0].score > self.default.score * (1 + 1e-6)

    def record(self) -> dict[str, Any]:
        """The ``loopkin place --json`` document."""
        return {
            "arm": self.arm,
            "objective": self.objective,
            "best": [p.record() for p in self.best],
            "default": self.default.record(),
            "improved": self.improved,
            "base": self.best[0].option,
            "starts": [p.record() for p in self.starts],
            "agreeing": self.agreeing,
            "bounds": self.bounds.tolist(),
            "evaluations": self.evaluations,
        }


def min_manipulability(arm: Arm, q: FloatArray) -> float:
    """The smallest manipulability sqrt(det(J Jᵀ)) of the tool's position Jacobian J over configurations q (N, nq)
    [m³ for three revolute joints; units mix with prismatic ones] (Yoshikawa's measure)."""
    from loopkin.joint_motion import position_jacobians

    jac = position_jacobians(arm.model, arm.model.createData(), arm.tool_frame_id, q)
    det = np.linalg.det(jac @ jac.transpose(0, 2, 1))
    return float(np.sqrt(np.maximum(det, 0.0)).min())


def _score(
    plan: Plan,
    spec: ArmSpec,
    x: FloatArray,
    objective: str,
    *,
    branch: str | None,
    limits: Any,
    fit_samples: int,
    full: bool = False,
    task: Mapping[str, Any],
) -> Placement:
    from loopkin.arms.registry import arm_from_spec
    from loopkin.errors import LoopkinError
    from loopkin.robots import base_pose

    xyz, yaw = np.array(x[:3], dtype=float), float(x[3])
    try:
        arm = arm_from_spec(spec, base_pose(xyz, yaw), limits=limits)
        result = fit(plan, arm, branch, fit_samples=FIT_SAMPLES if full else fit_samples, refine=full, **task)
    except LoopkinError as error:
        return Placement(xyz, yaw, 0.0, reason=str(error))
    if not result.feasible:
        return Placement(xyz, yaw, 0.0, result if full else None, reason=result.binding.reason)
    if result.max_condition > PLACE_CONDITION_LIMIT:
        reason = f"condition number {result.max_condition:.3g} > {PLACE_CONDITION_LIMIT:g}: too near a singularity"
        return Placement(xyz, yaw, 0.0, result if full else None, reason=reason)
    times, _ = fit_times(plan, fit_samples)
    manip = (
        min_manipulability(arm, unit_motion(plan, arm, times, branch, **task).q) if objective != "vmax" or full else 0.0
    )
    score = result.v_max if objective == "vmax" else manip
    return Placement(xyz, yaw, score, result if full else None, min_manipulability=manip if manip else math.nan)


@renamed_keyword("samples", "fit_samples")
def place(
    plan: Plan,
    name: str | ArmSpec,
    *,
    objective: str = "vmax",
    around: pin.SE3 | None = None,
    reach: float = 0.15,
    yaw_range: float = math.pi / 2,
    branch: str | None = None,
    limits: Any = None,
    fit_samples: int = PLACE_SAMPLES,
    popsize: int = 6,
    maxiter: int = 12,
    starts: int = 3,
    local_evaluations: int = 80,
    top: int = 3,
    seed: int = 0,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> PlaceResult:
    """Search the base of arm ``name`` (x, y, z within ``reach`` [m] of ``around`` — default the arm's default
    base — and yaw within ``yaw_range`` [rad] of its yaw) that maximises ``objective``: ``"vmax"`` (the fastest
    feasible speed, :func:`fit`) or ``"manipulability"`` (the smallest along the path); placements whose path is
    unreachable, leaves the position limits or passes within :data:`PLACE_CONDITION_LIMIT` of a singularity score 0.

    scipy's differential evolution (population ``popsize`` × 4, ``maxiter`` generations, Latin hypercube start with
    the default base as one member, seeded by ``seed``) explores the box, each candidate fitted on a grid of
    ``fit_samples`` (``samples``: its old name, deprecated); then bounded Nelder-Mead runs from the ``starts`` best
    distinct members (``local_evaluations`` calls each). The ``top`` best end points are re-fitted with
    :data:`FIT_SAMPLES` samples and refinement.

    ``name`` is a registry name or an :class:`~loopkin.arms.base.ArmSpec` (your own URDF, a changed home); ``ik``
    and ``orientation`` set the tool task as for :func:`~loopkin.pipeline.solve_arm`.
    """
    from scipy.optimize import differential_evolution, minimize
    from scipy.stats import qmc

    from loopkin.robots import arm_spec

    if objective not in OBJECTIVES:
        raise InvalidInput("objective", f"{objective!r}", " or ".join(OBJECTIVES))
    for parameter, value in (("reach", reach), ("yaw_range", yaw_range)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InvalidInput(parameter, f"{value!r}", "a finite number >= 0")
    spec = arm_spec(name) if isinstance(name, str) else name
    name = spec.name
    task: dict[str, Any] = {"ik": ik, "orientation": orientation}
    centre_pose = spec.default_base if around is None else around
    centre_rotation = np.asarray(centre_pose.rotation)
    centre = np.array([*np.asarray(centre_pose.translation), math.atan2(centre_rotation[1, 0], centre_rotation[0, 0])])
    half = np.array([reach, reach, reach, yaw_range])
    bounds = np.column_stack([centre - half, centre + half])
    free = half > 0.0
    calls = 0

    def score(x: FloatArray, full: bool = False) -> Placement:
        nonlocal calls
        calls += 1
        return _score(
            plan, spec, x, objective, branch=branch, limits=limits, fit_samples=fit_samples, full=full, task=task
        )

    def negative(y: FloatArray) -> float:
        x = centre.copy()
        x[free] = y
        return -score(x).score

    default = score(centre, full=True)
    dims = int(free.sum())
    if dims == 0:
        return PlaceResult(name, objective, (default,), default, (default,), 1, bounds, calls)
    box = bounds[free]
    population = max(popsize * dims, 5)  # scipy needs at least 5 members
    init = qmc.scale(qmc.LatinHypercube(d=dims, seed=seed).random(population), box[:, 0], box[:, 1])
    init[0] = centre[free]
    found = differential_evolution(negative, box, init=init, maxiter=maxiter, seed=seed, polish=False, tol=1e-8)
    order = np.argsort(found.population_energies)
    chosen: list[FloatArray] = []
    for k in order:  # distinct starts: at least 5% of the box apart
        y = found.population[k]
        if found.population_energies[k] < 0 and all(
            np.abs((y - c) / (box[:, 1] - box[:, 0])).max() > 0.05 for c in chosen
        ):
            chosen.append(y)
        if len(chosen) == starts:
            break
    ends: list[Placement] = []
    for y0 in chosen:
        local = minimize(
            negative,
            y0,
            method="Nelder-Mead",
            bounds=box,
            options={"maxfev": local_evaluations, "xatol": 1e-5, "fatol": 1e-9},
        )
        x = centre.copy()
        x[free] = local.x
        ends.append(score(x))
    ends.sort(key=lambda p: -p.score)
    if not ends:
        ends = [default]
    best_score = ends[0].score
    agreeing = sum(1 for p in ends if best_score > 0 and p.score >= best_score * (1 - 1e-3))

    def edges(p: Placement) -> tuple[str, ...]:
        x = np.array([*p.xyz, p.yaw])
        near = free & (np.minimum(x - bounds[:, 0], bounds[:, 1] - x) <= 1e-3 * (bounds[:, 1] - bounds[:, 0]))
        return tuple(n for n, e in zip(("x", "y", "z", "yaw"), near, strict=True) if e)

    refitted = (score(np.array([*p.xyz, p.yaw]), full=True) for p in ends[:top])
    best = tuple(sorted((dataclasses.replace(p, at_edge=edges(p)) for p in refitted), key=lambda p: -p.score))
    if default.score >= best[0].score * (1 - 1e-6):  # the default is as good (within 1e-6): keep it, say so
        best = (default, *best)
    return PlaceResult(name, objective, best, default, tuple(ends), agreeing, bounds, calls)
