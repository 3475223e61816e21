"""Plan and solve a request: :func:`plan` (the samples of the path), :func:`solve` (every arm along it) and
:func:`replay_page` (the replay HTML of the solved arms)."""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from loopkin.budget import Budget, current
from loopkin.errors import (
    InvalidInput,
    TooManySamples,
    TrajectoryError,
)
from loopkin.inputs import FloatArray
from loopkin.output.records import plan_csv_chunks, plan_record, solve_csv_chunks, solve_record
from loopkin.paths.plan import Plan
from loopkin.trajectory import CartesianSamples

if TYPE_CHECKING:
    from loopkin.pipeline import ArmSolution
from loopkin.api.arms import ArmLoader, default_loader
from loopkin.api.requests import ALL_ARMS, SAMPLES_PER_SEGMENT, PlanRequest, SolveRequest
from loopkin.api.speed import SpeedRequest


def _times(trajectory: Plan, dt: float, max_samples: int | None) -> FloatArray:
    """Uniform sample times every ``dt`` [s], refused with :class:`TooManySamples` beyond ``max_samples``
    (checked before the times are made)."""
    if max_samples is not None and math.isfinite(dt) and dt > 0:
        t_e = trajectory.duration
        if t_e / dt + 2 > max_samples:
            raise TooManySamples(
                "dt",
                f"dt={dt:g} s gives {t_e / dt + 1:.3g} samples over {t_e:.6g} s",
                f"dt >= {t_e / (max_samples - 2):.3g} s (at most {max_samples} samples per request)",
            )
    return trajectory.times(dt)


def check_resolution(trajectory: Plan, dt: float, *, shortest: float | None = None) -> None:
    """Refuse a ``dt`` [s] that leaves the shortest segment with fewer than :data:`SAMPLES_PER_SEGMENT` samples
    (peaks and limits are checked on the samples: every segment must have some). ``shortest`` [s]: that segment's
    duration as the speed law times it (:meth:`loopkin.api.speed.SpeedLaw.shortest_segment`; default the plan's
    own)."""
    shortest = trajectory.shortest_segment if shortest is None else shortest
    resolving = shortest / SAMPLES_PER_SEGMENT
    if dt > resolving:
        raise InvalidInput(
            "dt",
            f"dt={dt:g} s would leave the shortest segment ({shortest:.3g} s) with fewer than "
            f"{SAMPLES_PER_SEGMENT} samples",
            f"dt <= {resolving:.3g} s",
        )


@dataclass(frozen=True)
class PlanResult:
    """A planned trajectory and its uniform sample times ``times`` (N,) [s]; the samples are computed on first use
    (a summary needs none). Under a speed law other than the paper's, ``trajectory`` is the plan as the law timed it
    for the request's arm, ``planned`` the plan before (its geometry and lengths), ``speed`` what the JSON adds under
    ``speed_law`` (as :attr:`SolveResult.speed`); None: the paper's law, the output as before."""

    trajectory: Plan
    times: FloatArray
    speed: dict[str, Any] | None = None
    planned: Plan | None = None

    @functools.cached_property
    def samples(self) -> CartesianSamples:
        """The trajectory sampled at :attr:`times`."""
        return self.trajectory.sample(self.times)

    def record(self) -> dict[str, Any]:
        """The ``loopkin plan --json`` document (geometry, timing, lengths; SI units; ``speed_law``: the law's
        record, whose ``duration`` is the retimed plan's)."""
        record = plan_record(self.trajectory if self.planned is None else self.planned)
        if self.speed is not None:
            record["speed_law"] = self.speed
        return record

    def columns(self) -> dict[str, Any]:
        """The samples as columns (numpy arrays, no copies): ``t`` (N,) [s]; ``segment`` (N,) index into
        ``segments``; ``position`` (N, 3) [m], ``velocity`` [m/s], ``acceleration`` [m/s²], ``jerk`` [m/s³];
        ``distance`` (N,) [m] travelled since B."""
        s = self.samples
        return {
            "segments": list(s.names),
            "t": s.t,
            "segment": s.segment,
            "position": s.position,
            "velocity": s.velocity,
            "acceleration": s.acceleration,
            "jerk": s.jerk,
            "distance": s.distance,
        }

    def csv_chunks(self, rows: int = 4096) -> Iterator[str]:
        """The ``loopkin plan --csv`` file in pieces of ``rows`` rows (the header first)."""
        return plan_csv_chunks(self.samples, rows)


def plan(
    request: PlanRequest,
    *,
    max_samples: int | None = None,
    budget: Budget | None = None,
    speed: SpeedRequest | None = None,
    arm: str = ALL_ARMS,
    load: ArmLoader = default_loader,
) -> PlanResult:
    """Plan ``request`` with samples every ``request.dt`` (at most ``max_samples`` when given; :class:`TooManySamples`
    beyond, as beyond the library's own cap, or beyond the memory ``budget``: :mod:`loopkin.budget`), computed when
    first asked for.

    ``speed`` (default the paper's law): the speed law that times the path; a law that times it per arm (``fastest``)
    needs one ``arm`` (a registry name or alias; the default, :data:`ALL_ARMS`, is refused: the law times the path
    for an arm), on its default base with its own limits (``load`` obtains it), and samples every
    ``law.dt(request.dt)`` [s]; one arm with the paper's law is refused (its plan is every arm's).
    """
    speed = SpeedRequest() if speed is None else speed
    law = speed.law()
    planned = request.trajectory()
    if arm != ALL_ARMS and not law.per_arm:
        raise InvalidInput(
            "arm",
            f"speed_law {law.name} plans the same path for every arm",
            f"arm {ALL_ARMS}, or arm NAME with speed_law fastest",
            related=("speed_law",),
        )
    one = None
    if arm != ALL_ARMS:  # the path as solve plans it for this arm (its own defaults: the Panda's clothoids)
        arm_request = SolveRequest(path=request, arm=arm)
        one, planned = arm_request.arms[0], arm_request.path.trajectory()  # UnknownArm for a bad name
    dt = law.dt(request.dt)
    trajectory = law.timed(planned, None if one is None else load(one, None), speed)
    times = _times(trajectory, dt, max_samples)  # the caps first (times alone are at most 80 MB)
    current(budget).check_samples(trajectory.duration, dt, ())
    if not law.per_arm:
        return PlanResult(trajectory, times)
    return PlanResult(trajectory, times, law.record(trajectory, dt, speed), planned)


@dataclass(frozen=True)
class SolveResult:
    """The plan, its samples and one :class:`~loopkin.pipeline.ArmSolution` per solved arm, in request order;
    ``failed``: the :class:`~loopkin.errors.TrajectoryError` of each arm whose motion is infeasible (only with
    ``solve(..., keep_going=True)``; otherwise the first one is raised)."""

    trajectory: Plan
    samples: CartesianSamples
    solutions: tuple[ArmSolution, ...]
    failed: tuple[TrajectoryError, ...] = ()
    #: Per solution, what the speed law adds to its JSON under ``speed_law`` (empty or None: the paper's law, the
    #: output as before). With ``speed_law="fastest"`` each arm has its own retimed plan: ``trajectory`` and
    #: ``samples`` are the first arm's, each solution's motion its own.
    speed: tuple[dict[str, Any] | None, ...] = ()

    @property
    def passed(self) -> bool:
        """Every arm solved and every check of every arm passed."""
        return not self.failed and all(s.passed for s in self.solutions)

    def records(self) -> list[dict[str, Any]]:
        """The ``loopkin solve --json`` document of each arm."""
        records = [solve_record(s) for s in self.solutions]
        for record, speed in zip(records, self.speed, strict=False):
            if speed is not None:
                record["speed_law"] = speed
        return records

    @staticmethod
    def columns(solution: ArmSolution) -> dict[str, FloatArray]:
        """One arm's motion as columns: ``t`` (N,) [s]; ``q``, ``qd``, ``qdd`` (N, nv) [rad or m, per s, per s²];
        ``tau`` (N, nv) [N·m or N]; ``tool`` (N, 3) [m] the FK tool position in the world frame."""
        m = solution.motion
        return {"t": m.t, "q": m.q, "qd": m.qd, "qdd": m.qdd, "tau": solution.tau, "tool": solution.tool_world}

    @staticmethod
    def csv_chunks(solution: ArmSolution, rows: int = 4096) -> Iterator[str]:
        """The ``loopkin solve --csv`` file of one arm in pieces of ``rows`` rows (the header first)."""
        return solve_csv_chunks(solution, rows)


def solve(
    request: SolveRequest,
    *,
    max_samples: int | None = None,
    load: ArmLoader = default_loader,
    num_threads: int = 1,
    keep_going: bool = False,
    budget: Budget | None = None,
) -> SolveResult:
    """Plan, check the sampling, and solve every arm of ``request``.

    ``load`` obtains each arm (default :func:`loopkin.robots.load_arm`; a server passes arms loaded once);
    ``num_threads`` goes to the torque stage (1 in anything concurrent); ``keep_going``: an arm whose motion is
    infeasible (:class:`~loopkin.errors.TrajectoryError`) is recorded in ``failed`` and the other arms are still
    solved, instead of raising at the first. A request over the memory ``budget`` (default: the environment's,
    :mod:`loopkin.budget`) is refused before anything is sampled (:class:`~loopkin.budget.OverBudget`).
    """
    from loopkin.pipeline import solve_arm

    names = request.check()
    law = request.speed.law()
    base = request.base_pose()
    plan_ = request.path.trajectory()
    dt = law.dt(request.path.dt)

    def sampled(trajectory: Plan, joints: list[int]) -> tuple[Plan, CartesianSamples]:
        """``trajectory`` checked at ``dt`` (resolution, sample cap, memory budget) and sampled."""
        check_resolution(trajectory, dt, shortest=law.shortest_segment(trajectory))
        times = _times(trajectory, dt, max_samples)  # the caps first (times alone are at most 80 MB)
        current(budget).check_samples(trajectory.duration, dt, joints)
        return trajectory, trajectory.sample(times)

    # A law that times the plan once for every arm (the paper's) is checked and sampled before any arm is loaded.
    shared = None if law.per_arm else sampled(law.timed(plan_, None, request.speed), _joints(request, names))
    if request.customised:
        load = request.load_arm
    orientation = request.orientation_target()
    solutions: list[ArmSolution] = []
    failed: list[TrajectoryError] = []
    speed: list[dict[str, Any] | None] = []
    first = shared
    for name in names:
        try:
            arm = load(name, base)
            trajectory, samples = shared or sampled(
                law.timed(plan_, arm, request.speed, branch=request.branch, ik=request.ik, orientation=orientation),
                _joints(request, [name]),
            )
            solutions.append(
                solve_arm(
                    trajectory,
                    samples,
                    arm,
                    request.branch,
                    validate=request.validate,
                    enforce_limits=request.enforce_limits,
                    num_threads=num_threads,
                    ik=request.ik,
                    orientation=orientation,
                )
            )
            speed.append(law.record(trajectory, dt, request.speed))
            first = first or (trajectory, samples)
        except TrajectoryError as error:
            if not keep_going:
                raise
            failed.append(error)
    trajectory, samples = first if first is not None else (plan_, plan_.sample(plan_.times(dt)))
    return SolveResult(trajectory, samples, tuple(solutions), tuple(failed), tuple(speed))


def _joints(request: SolveRequest, names: Sequence[str]) -> list[int]:
    """The joint count of each arm of ``request`` for the memory estimate (a URDF's is not known before it is
    parsed: :data:`loopkin.budget.DEFAULT_JOINTS`)."""
    from loopkin.arms.registry import arm_spec
    from loopkin.budget import DEFAULT_JOINTS

    return [DEFAULT_JOINTS if request.urdf is not None else len(arm_spec(name).joint_names) for name in names]


def replay_motion(result: SolveResult) -> tuple[list[Any], FloatArray]:
    """The replay's arms (:class:`~loopkin.output.replay.ReplayArm`) and their one clock ``t`` (N,) [s]. Under a law
    that times each arm on its own (``fastest``) the arms' durations differ: the clock is the longest motion's (every
    arm is sampled at the same period from 0, so each shorter clock is its start), and an arm that has arrived stays
    at its last sample, at rest there, until the clock ends."""
    from dataclasses import replace

    import numpy as np

    from loopkin.output.replay import replay_arms

    arms, t = replay_arms(result.trajectory, result.solutions), result.samples.t
    if all(len(arm.q) == len(t) for arm in arms):  # one clock already (the paper's law: the plan's samples)
        return arms, t
    t = max((s.motion.t for s in result.solutions), key=len)
    padded = []
    for arm in arms:
        n = len(arm.q)
        if n < t.size:
            arm = replace(arm, q=np.concatenate([arm.q[:-1], np.repeat(arm.q[-1:], t.size - n + 1, axis=0)]))
        padded.append(arm)
    return padded, t


def replay_page(
    request: SolveRequest,
    *,
    slowdown: float = 1.0,
    max_samples: int | None = None,
    load: ArmLoader = default_loader,
    num_threads: int = 1,
    budget: Budget | None = None,
) -> str:
    """The self-contained replay HTML of the arms of ``request`` (``slowdown``: play K times slower). The replay
    shows the motion only, so the arms are solved without the cross-checks (:func:`replay_motion`: one clock)."""
    from dataclasses import replace

    from loopkin.output.replay import replay_html

    result = solve(
        replace(request, validate=False), max_samples=max_samples, load=load, num_threads=num_threads, budget=budget
    )
    arms, t = replay_motion(result)
    return replay_html(arms, t, slowdown=slowdown)
