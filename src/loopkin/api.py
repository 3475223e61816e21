"""The service layer: typed requests and results, and the rules about them, shared by the CLI and the HTTP app.

Both front ends build a :class:`PlanRequest` or :class:`SolveRequest`, call :func:`plan` or :func:`solve` (or
:func:`replay_page`), and present the result: the CLI as text, JSON and CSV files, the HTTP app as JSON, CSV and
HTML bodies. Every rule about what may be asked lives here, not in a front end:

- the defaults are the paper's example (Table 1, §3): B, M, E, Δ = 0.02 m, v_max = 0.25 m/s, dt = 1 ms;
- solving needs at least :data:`SAMPLES_PER_SEGMENT` samples on every segment (the limit and finite-difference
  checks run on the samples: a loop shorter than dt would go unseen);
- ``branch`` and ``base`` apply to one arm only (the arms have different branches and bases); a front end's own
  one-arm outputs (a CSV file) go through :meth:`SolveRequest.require_one_arm`;
- a front end may cap the samples of one request (``max_samples``); beyond it :class:`TooManySamples`.

Failures are :class:`~loopkin.errors.LoopkinError`\\ s whose words name parameters (``B``, ``vmax``, ``dt``,
``arm``), never a CLI flag or an HTTP field; :func:`error_fields` gives their parts as plain data.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.errors import (
    InvalidInput,
    JointLimitExceeded,
    LoopkinError,
    SingularConfiguration,
    TooManySamples,
    TrajectoryError,
    UnknownName,
    UnreachablePoint,
)
from loopkin.inputs import FloatArray
from loopkin.output.records import plan_csv_chunks, plan_record, solve_csv_chunks, solve_record
from loopkin.paths.plan import Plan
from loopkin.paths.polyline import plan_polyline
from loopkin.trajectory import CartesianSamples, plan_loop

if TYPE_CHECKING:
    import pinocchio as pin

    from loopkin.arms.base import ArmSpec
    from loopkin.feasibility import Comparison, Fit, PlaceResult, RadiusSweep
    from loopkin.limits import LimitsTable
    from loopkin.pipeline import ArmSolution
    from loopkin.robots import Arm

#: The paper's example (Table 1, §3): corner points [m], loop size Δ [m], loop speed [m/s]; sampled every 1 ms.
PAPER_B = (0.5, 0.5, 1.0)
PAPER_M = (0.54, 0.53, 1.0)
PAPER_E = (0.54, 0.5, 1.0)
PAPER_DELTA = 0.02  # [m]
PAPER_VMAX = 0.25  # [m/s]
DEFAULT_DT = 0.001  # [s]

#: Solving needs at least this many samples on every segment (the joint-limit and finite-difference checks run on
#: samples; a loop shorter than dt would go unseen).
SAMPLES_PER_SEGMENT = 4
#: The ``arm`` value that asks for every arm of the registry, side by side.
ALL_ARMS = "all"


@dataclass(frozen=True)
class PlanRequest:
    """The path options. Corner points ``B``, ``M``, ``E`` (3,) [m] in the world frame; the loop size as ``delta``
    (distance M to the loop centre O1) [m] or ``radius`` [m] (neither: Δ of the paper); loop speed ``vmax``
    [m/s]; sample period ``dt`` [s]. Defaults: the paper's example. Values are checked when planning."""

    B: Sequence[float] = PAPER_B
    M: Sequence[float] = PAPER_M
    E: Sequence[float] = PAPER_E
    delta: float | None = None
    radius: float | None = None
    vmax: float = PAPER_VMAX
    dt: float = DEFAULT_DT
    #: A polyline instead of B, M, E: (n, 3) waypoints [m], n ≥ 3, and one strategy for every corner or one each.
    waypoints: Sequence[Sequence[float]] | None = None
    corners: str | Sequence[str] = "loop"
    #: Blend size: largest distance from the corner point [m] (or ``radius``).
    tolerance: float | None = None
    #: "none" or "clothoid" (loops and blends), with ``clothoid_length`` [m] or ``jerk_max`` [m/s³].
    transition: str = "none"
    clothoid_length: float | None = None
    jerk_max: float | None = None

    @property
    def is_polyline(self) -> bool:
        """Whether this asks for more than the paper's loop (waypoints, other strategies or transitions)."""
        return self.waypoints is not None or self.corners != "loop" or self.transition != "none" or (
            self.tolerance is not None or self.clothoid_length is not None or self.jerk_max is not None)  # fmt: skip

    def trajectory(self) -> Plan:
        """The planned trajectory (paper §2, or a polyline); :class:`InvalidInput` for a bad option."""
        if not self.is_polyline:
            delta = PAPER_DELTA if self.delta is None and self.radius is None else self.delta
            return plan_loop(self.B, self.M, self.E, v_max=self.vmax, delta=delta, radius=self.radius)
        points = [self.B, self.M, self.E] if self.waypoints is None else self.waypoints
        return plan_polyline(points, self.corners, v_max=self.vmax, delta=self.delta, radius=self.radius,
                             tolerance=self.tolerance, transition=self.transition,
                             clothoid_length=self.clothoid_length, jerk_max=self.jerk_max)  # fmt: skip


def _times(trajectory: Plan, dt: float, max_samples: int | None) -> FloatArray:
    """Uniform sample times every ``dt`` [s], refused with :class:`TooManySamples` beyond ``max_samples``
    (checked before the times are made)."""
    if max_samples is not None and math.isfinite(dt) and dt > 0:
        t_e = trajectory.duration
        if t_e / dt + 2 > max_samples:
            raise TooManySamples("dt", f"dt={dt:g} s gives {t_e / dt + 1:.3g} samples over {t_e:.6g} s",
                                 f"dt >= {t_e / (max_samples - 2):.3g} s (at most {max_samples} samples per "
                                 "request)")  # fmt: skip
    return trajectory.times(dt)


def check_resolution(trajectory: Plan, dt: float) -> None:
    """Refuse a ``dt`` [s] that leaves the shortest segment with fewer than :data:`SAMPLES_PER_SEGMENT` samples
    (peaks and limits are checked on the samples: every segment must have some)."""
    shortest = trajectory.shortest_segment
    resolving = shortest / SAMPLES_PER_SEGMENT
    if dt > resolving:
        raise InvalidInput("dt", f"dt={dt:g} s would leave the shortest segment ({shortest:.3g} s) with fewer than "
                           f"{SAMPLES_PER_SEGMENT} samples", f"dt <= {resolving:.3g} s")  # fmt: skip


@dataclass(frozen=True)
class PlanResult:
    """A planned trajectory and its uniform sample times ``times`` (N,) [s]; the samples are computed on first use
    (a summary needs none)."""

    trajectory: Plan
    times: FloatArray

    @functools.cached_property
    def samples(self) -> CartesianSamples:
        """The trajectory sampled at :attr:`times`."""
        return self.trajectory.sample(self.times)

    def record(self) -> dict[str, Any]:
        """The ``loopkin plan --json`` document (geometry, timing, lengths; SI units)."""
        return plan_record(self.trajectory)

    def columns(self) -> dict[str, Any]:
        """The samples as columns (numpy arrays, no copies): ``t`` (N,) [s]; ``segment`` (N,) index into
        ``segments``; ``position`` (N, 3) [m], ``velocity`` [m/s], ``acceleration`` [m/s²], ``jerk`` [m/s³];
        ``distance`` (N,) [m] travelled since B."""
        s = self.samples
        return {"segments": list(s.names), "t": s.t, "segment": s.segment, "position": s.position,
                "velocity": s.velocity, "acceleration": s.acceleration, "jerk": s.jerk,
                "distance": s.distance}  # fmt: skip

    def csv_chunks(self, rows: int = 4096) -> Iterator[str]:
        """The ``loopkin plan --csv`` file in pieces of ``rows`` rows (the header first)."""
        return plan_csv_chunks(self.samples, rows)


def plan(request: PlanRequest, *, max_samples: int | None = None) -> PlanResult:
    """Plan ``request`` with samples every ``request.dt`` (at most ``max_samples`` when given; :class:`TooManySamples`
    beyond, as beyond the library's own cap), computed when first asked for."""
    trajectory = request.trajectory()
    return PlanResult(trajectory, _times(trajectory, request.dt, max_samples))


#: How a front end obtains an arm: ``load(name, base)`` with ``base`` world_from_base or None (the default base).
ArmLoader = Callable[[str, "pin.SE3 | None"], "Arm"]


def _default_loader(name: str, base: pin.SE3 | None) -> Arm:
    from loopkin.robots import load_arm

    return load_arm(name, base)


def arm_names() -> tuple[str, ...]:
    """The arms :data:`ALL_ARMS` solves side by side: the paper's three."""
    from loopkin.robots import ARM_NAMES

    return tuple(ARM_NAMES)


def registry_names() -> tuple[str, ...]:
    """Every name ``arm`` may take besides :data:`ALL_ARMS`: the paper's three and the example-robot-data arms."""
    from loopkin.robots import ALL_ARM_NAMES

    return tuple(ALL_ARM_NAMES)


@dataclass(frozen=True)
class SolveRequest:
    """Plan ``path``, then solve ``arm`` (a registry name, or :data:`ALL_ARMS` for every arm) along it.

    ``branch``: the IK branch to keep (one arm; None: the arm's default, the paper's); ``base``: x, y, z [m] and
    optionally a turn about the vertical axis, yaw [rad] (one arm; None: the arm's default base); ``limits``: a
    limits file (TOML, :mod:`loopkin.limits`; a file the process can read, not for untrusted callers) or a
    :class:`LimitsDocument` (the table of :func:`limits_table`, e.g. from a request body), merged over the arm's own
    per joint and quantity (one arm); ``validate``: run the cross-checks; ``enforce_limits``: refuse a motion that
    leaves the joint limits.
    """

    path: PlanRequest = field(default_factory=PlanRequest)
    arm: str = ALL_ARMS
    branch: str | None = None
    base: Sequence[float] | None = None
    limits: str | Path | LimitsDocument | None = None
    validate: bool = True
    enforce_limits: bool = True
    ik: str | None = None
    orientation: str | None = None
    tool_rpy: Sequence[float] | None = None
    urdf: str | Path | None = None
    tool_frame: str | None = None
    lock: Mapping[str, float] | None = None
    package_dirs: Sequence[str] = ()
    #: Joint → value [rad or m]: the joints the redundancy rule holds (first, in this order) and where; and joints
    #: of the home configuration (the IK's start; the default base follows it). One arm.
    hold: Mapping[str, float] | None = None
    home: Mapping[str, float] | None = None

    @property
    def arms(self) -> tuple[str, ...]:
        """The arm names this request solves; :class:`UnknownArm` for a name the registry lacks."""
        from loopkin.errors import UnknownArm

        if self.urdf is not None:
            if self.arm != ALL_ARMS:
                raise InvalidInput("urdf", "a URDF is an arm of its own", "urdf without arm, or arm without urdf")
            if not self.tool_frame:
                raise InvalidInput("tool_frame", "a URDF needs its tool frame named", "tool_frame NAME with urdf")
            return (Path(self.urdf).stem,)
        if self.tool_frame is not None or self.lock or self.package_dirs:
            raise InvalidInput("tool_frame", "tool_frame, lock and package_dirs belong to a URDF", "urdf PATH")
        if self.arm == ALL_ARMS:
            return arm_names()
        names = registry_names()
        if self.arm not in names:
            raise UnknownArm("arm", str(self.arm), (*names, ALL_ARMS))
        return (self.arm,)

    def orientation_target(self) -> Any:
        """The :class:`~loopkin.ik.tasks.Orientation` of ``orientation`` and ``tool_rpy``."""
        from loopkin.ik.tasks import Orientation

        if self.tool_rpy is None:
            return Orientation(self.orientation)
        if self.orientation == "free":
            raise InvalidInput("tool_rpy", "a free orientation has no target", "tool_rpy with orientation fixed/axis")
        return Orientation.from_rpy(self.orientation, tuple(self.tool_rpy))

    @property
    def customised(self) -> bool:
        """Whether an arm of this request differs from the registry's own (a URDF, limits, home or hold)."""
        return self.urdf is not None or self.limits is not None or bool(self.home) or bool(self.hold)

    def arm_spec(self, name: str) -> tuple[ArmSpec, str | Path | LimitsTable | None]:
        """The entry of arm ``name`` of this request, your own ``urdf`` or the registry's, with ``home`` and
        ``hold`` applied (:func:`loopkin.arms.registry.with_home`), and the ``limits`` to merge over its own."""
        from loopkin.arms.registry import arm_spec, with_home

        if self.urdf is not None:
            from loopkin.arms.urdf import urdf_spec

            assert self.tool_frame is not None
            spec = urdf_spec(self.urdf, self.tool_frame, self.lock, tuple(self.package_dirs))
        else:
            spec = arm_spec(name)
        limits = self.limits.table(spec) if isinstance(self.limits, LimitsDocument) else self.limits
        return with_home(spec, self.home, self.hold), limits

    def load_arm(self, name: str, base: pin.SE3 | None) -> Arm:
        """Arm ``name`` of this request (:meth:`arm_spec`) on ``base`` (world_from_base; None: its default)."""
        from loopkin.arms.registry import arm_from_spec

        spec, limits = self.arm_spec(name)
        arm: Arm = arm_from_spec(spec, base, limits=limits)
        return arm

    def load_arms(self) -> list[Arm]:
        """Every arm of this request (:meth:`check` first), on ``base`` or its default base."""
        names = self.check()
        base = self.base_pose()
        return [self.load_arm(name, base) for name in names]

    def require_one_arm(self, parameter: str, problem: str) -> None:
        """Refuse ``parameter`` (an option that applies to one arm) when this request solves several."""
        if len(self.arms) > 1:
            raise InvalidInput(parameter, problem, f"{parameter} together with a single arm")

    def base_pose(self) -> pin.SE3 | None:
        """world_from_base from ``base`` (x, y, z [m] or x, y, z, yaw [m, rad]), None for the default base."""
        if self.base is None:
            return None
        from loopkin.robots import base_pose

        values = tuple(self.base)
        if len(values) not in (3, 4, 6):
            raise InvalidInput("base", f"got {len(values)} values", "x,y,z or x,y,z,yaw or x,y,z,roll,pitch,yaw")
        if len(values) == 6:
            from loopkin.arms.base import base_pose_rpy

            return base_pose_rpy(values[:3], values[3:])
        return base_pose(values[:3], float(values[3]) if len(values) == 4 else 0.0)

    def check(self) -> tuple[str, ...]:
        """Every rule that needs no planning; returns the arm names."""
        names = self.arms
        if self.branch is not None:
            self.require_one_arm("branch", "the arms have different branches")
        if self.base is not None:
            self.require_one_arm("base", "each arm stands on its own base")
        if self.limits is not None:
            self.require_one_arm("limits", "a limits file names one arm's joints")
        if self.ik is not None:
            self.require_one_arm("ik", "the arms have different IK solvers")
        if self.orientation is not None or self.tool_rpy is not None:
            self.require_one_arm("orientation", "the orientation task is set per arm")
        if self.hold:
            self.require_one_arm("hold", "the arms have different joints")
        if self.home:
            self.require_one_arm("home", "the arms have different joints")
        return names


@dataclass(frozen=True)
class SolveResult:
    """The plan, its samples and one :class:`~loopkin.pipeline.ArmSolution` per solved arm, in request order;
    ``failed``: the :class:`~loopkin.errors.TrajectoryError` of each arm whose motion is infeasible (only with
    ``solve(..., keep_going=True)``; otherwise the first one is raised)."""

    trajectory: Plan
    samples: CartesianSamples
    solutions: tuple[ArmSolution, ...]
    failed: tuple[TrajectoryError, ...] = ()

    @property
    def passed(self) -> bool:
        """Every arm solved and every check of every arm passed."""
        return not self.failed and all(s.passed for s in self.solutions)

    def records(self) -> list[dict[str, Any]]:
        """The ``loopkin solve --json`` document of each arm."""
        return [solve_record(s) for s in self.solutions]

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
    load: ArmLoader = _default_loader,
    num_threads: int = 1,
    keep_going: bool = False,
) -> SolveResult:
    """Plan, check the sampling, and solve every arm of ``request``.

    ``load`` obtains each arm (default :func:`loopkin.robots.load_arm`; a server passes arms loaded once);
    ``num_threads`` goes to the torque stage (1 in anything concurrent); ``keep_going``: an arm whose motion is
    infeasible (:class:`~loopkin.errors.TrajectoryError`) is recorded in ``failed`` and the other arms are still
    solved, instead of raising at the first.
    """
    from loopkin.pipeline import solve_arm

    names = request.check()
    base = request.base_pose()
    trajectory = request.path.trajectory()
    check_resolution(trajectory, request.path.dt)
    samples = trajectory.sample(_times(trajectory, request.path.dt, max_samples))
    if request.customised:
        load = request.load_arm
    orientation = request.orientation_target()
    solutions: list[ArmSolution] = []
    failed: list[TrajectoryError] = []
    for name in names:
        try:
            solutions.append(solve_arm(trajectory, samples, load(name, base), request.branch,
                                       validate=request.validate, enforce_limits=request.enforce_limits,
                                       num_threads=num_threads, ik=request.ik, orientation=orientation))  # fmt: skip
        except TrajectoryError as error:
            if not keep_going:
                raise
            failed.append(error)
    return SolveResult(trajectory, samples, tuple(solutions), tuple(failed))


#: The fewest samples :func:`fit` takes along the path (``loopkin fit --samples``).
FIT_MIN_SAMPLES = 10


def _fit_samples(samples: int | None, max_samples: int | None) -> int:
    """``samples`` of :func:`fit` and :func:`compare` (None: the default), checked."""
    from loopkin.feasibility import FIT_SAMPLES

    samples = FIT_SAMPLES if samples is None else samples
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < FIT_MIN_SAMPLES:
        raise InvalidInput("samples", f"got {samples!r}", f"a whole number of at least {FIT_MIN_SAMPLES}")
    if max_samples is not None and samples > max_samples:
        raise TooManySamples("samples", f"{samples} samples along the path", f"at most {max_samples}")
    return samples


def _request_arms(request: SolveRequest, load: ArmLoader) -> list[Arm]:
    """Every arm of ``request`` (:meth:`SolveRequest.check` first) on its base, by ``load`` unless the request
    customises them (then :meth:`SolveRequest.load_arm`)."""
    names = request.check()
    base = request.base_pose()
    loader = request.load_arm if request.customised else load
    return [loader(name, base) for name in names]


def fit(
    request: SolveRequest,
    *,
    samples: int | None = None,
    jerk_impulses: str = "infeasible",
    max_samples: int | None = None,
    load: ArmLoader = _default_loader,
    arms: Sequence[Arm] | None = None,
) -> list[Fit]:
    """``loopkin fit``: the fastest feasible speed of every arm of ``request`` along its path (its ``vmax`` does
    not matter: the geometry does), with which joint and limit bind it (:func:`loopkin.feasibility.fit`).

    ``samples``: the grid along the path for the closed-form bounds (default
    :data:`loopkin.feasibility.FIT_SAMPLES`; ≥ :data:`FIT_MIN_SAMPLES`; at most
    ``max_samples`` where a front end caps it, beyond that :class:`TooManySamples`); ``jerk_impulses`` as for
    :func:`loopkin.feasibility.fit`; ``load`` and ``arms`` as for :func:`compare`. The tool task (``ik``,
    ``orientation``, ``tool_rpy``) is checked on every arm before any fit runs.
    """
    from loopkin.feasibility import check_task
    from loopkin.feasibility import fit as fit_arm

    samples = _fit_samples(samples, max_samples)
    arms = _request_arms(request, load) if arms is None else arms
    trajectory = request.path.trajectory()
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    for arm in arms:
        check_task(trajectory, arm, request.branch, **task)
    return [fit_arm(trajectory, arm, request.branch, samples=samples, jerk_impulses=jerk_impulses, **task)
            for arm in arms]  # fmt: skip


#: The most loop radii one radius sweep of :func:`compare` takes.
MAX_RADII = 100


@dataclass(frozen=True)
class CompareResult:
    """:func:`compare`'s answer: ``comparison`` (every strategy on every arm, at its fastest feasible speed and at
    the request's ``vmax``), ``sweeps`` (per arm, the loop's fastest speed and cycle time against its radius; empty
    unless asked for) and ``loop_radius`` [m], the radius of the loop compared (None: no loop was planned)."""

    comparison: Comparison
    sweeps: tuple[RadiusSweep, ...]
    loop_radius: float | None

    def record(self) -> dict[str, Any]:
        """The ``loopkin compare --json`` document."""
        return {**self.comparison.record(), "radius_sweep": [s.record() for s in self.sweeps]}


def compare(
    request: SolveRequest,
    *,
    strategies: Sequence[str] | None = None,
    radii: Sequence[float] | None = None,
    sweep: bool = False,
    samples: int | None = None,
    jerk_impulses: str = "infeasible",
    max_samples: int | None = None,
    load: ArmLoader = _default_loader,
    arms: Sequence[Arm] | None = None,
) -> CompareResult:
    """``loopkin compare``: the corner ``strategies`` (default all of :data:`loopkin.feasibility.STRATEGIES`)
    through the request's corner points (B, M, E or its waypoints), on every arm of the request, each at its own
    fastest feasible speed and all at the request's ``vmax`` (:func:`loopkin.feasibility.compare`).

    The request's loop size (``delta`` or ``radius``), ``tolerance`` (blends), ``clothoid_length`` or ``jerk_max``
    (the clothoid loop) shape the strategies; its ``corners`` and ``transition`` are refused (each strategy is
    planned here). ``radii`` [m] (1 to :data:`MAX_RADII`, each > 0), or ``sweep`` for the default radii (9, from
    0.25 to 4 × the loop's, by factors of √2), add the loop's radius sweep per arm. ``samples``,
    ``jerk_impulses`` and ``max_samples`` as for :func:`fit`; ``arms``: the request's arms, already loaded by a
    front end that checked them (else loaded here with ``load``, as :func:`solve` does).
    """
    from loopkin.feasibility import STRATEGIES, check_task, corner_plans, radius_sweep
    from loopkin.feasibility import compare as compare_arms

    path = request.path
    if path.corners != "loop":
        raise InvalidInput("corners", "compare plans every strategy itself", "strategies S,S,… instead")
    if path.transition != "none":
        raise InvalidInput("transition", "compare plans every strategy itself", "strategies clothoid_loop,… instead")
    samples = _fit_samples(samples, max_samples)
    chosen = STRATEGIES if strategies is None else tuple(strategies)
    if not chosen:
        raise InvalidInput("strategies", "no strategy given", f"some of {', '.join(STRATEGIES)}")
    if radii is not None:
        values = tuple(radii)
        if not 1 <= len(values) <= MAX_RADII or not all(math.isfinite(r) and r > 0 for r in values):
            raise InvalidInput("radii", f"got {len(values)} values: {list(values)[:5]}",
                               f"1 to {MAX_RADII} radii, each a finite number > 0 [m]")  # fmt: skip
    arms = _request_arms(request, load) if arms is None else arms
    points = [path.B, path.M, path.E] if path.waypoints is None else list(path.waypoints)
    delta = PAPER_DELTA if path.delta is None and path.radius is None else path.delta
    plans, missing = corner_plans(points, chosen, v_max=path.vmax, delta=delta, radius=path.radius,
                                  tolerance=path.tolerance, clothoid_length=path.clothoid_length,
                                  jerk_max=path.jerk_max)  # fmt: skip
    task: dict[str, Any] = {"ik": request.ik, "orientation": request.orientation_target()}
    if plans:
        for arm in arms:
            check_task(next(iter(plans.values())), arm, request.branch, **task)
    comparison = compare_arms(plans, arms, np.asarray(points, dtype=float), common_speed=path.vmax,
                              branch=request.branch, samples=samples, jerk_impulses=jerk_impulses, missing=missing,
                              **task)  # fmt: skip
    loop = plans.get("loop")
    loop_radius = None if loop is None else float(loop.corners[0].geometry["R"])
    sweeps: list[RadiusSweep] = []
    if sweep or radii is not None:
        if loop_radius is None:
            raise InvalidInput("radii", "the radius sweep varies the loop, and no loop was planned",
                               "strategies with loop")  # fmt: skip
        swept = tuple(radii) if radii is not None else tuple(loop_radius * 2.0 ** (k / 2) for k in range(-4, 5))
        sweeps = [radius_sweep(lambda R: plan_polyline(points, "loop", v_max=path.vmax, radius=R), arm, swept,
                               branch=request.branch, **task) for arm in arms]  # fmt: skip
    return CompareResult(comparison, tuple(sweeps), loop_radius)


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
    from loopkin.feasibility import check_task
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
        check_task(trajectory, arm, request.branch, **task)
    return [place_arm(trajectory, spec, objective=objective, around=arm.base if base is not None else None,
                      reach=reach, yaw_range=yaw_range, branch=request.branch, limits=limits, seed=seed,
                      maxiter=maxiter, popsize=popsize, **task)
            for (spec, limits), arm in zip(entries, arms, strict=True)]  # fmt: skip


def replay_page(
    request: SolveRequest,
    *,
    slowdown: float = 1.0,
    max_samples: int | None = None,
    load: ArmLoader = _default_loader,
    num_threads: int = 1,
) -> str:
    """The self-contained replay HTML of the arms of ``request`` (``slowdown``: play K times slower). The replay
    shows the motion only, so the arms are solved without the cross-checks."""
    from dataclasses import replace

    from loopkin.output.replay import replay_arms, replay_html

    result = solve(replace(request, validate=False), max_samples=max_samples, load=load, num_threads=num_threads)
    return replay_html(replay_arms(result.trajectory, result.solutions), result.samples.t, slowdown=slowdown)


def arm_record(name: str, load: ArmLoader = _default_loader) -> dict[str, Any]:
    """What the registry knows about arm ``name``: joints (kind, unit), limits, IK branches, tool frame, default
    base (4×4 world_from_base, row-major) and why it sits there. Unknown limits (``inf``) are None."""
    arm = load(name, None)
    spec, limits = arm.spec, arm.limits

    def bound(values: FloatArray) -> list[float | None]:
        return [float(v) if math.isfinite(v) else None for v in values]

    return {
        "name": spec.name,
        "source": spec.source,
        "dof": int(arm.model.nv),
        "nq": int(arm.model.nq),
        "ik": list(spec.ik_solvers),
        "default_orientation": spec.default_orientation,
        "hold_order": list(spec.hold_order),
        "held": list(spec.held),
        "locked": {str(k): float(v) for k, v in spec.locked.items()},
        "limits_source": dict(limits.sources),
        "urdf": str(spec.urdf_path),
        "joints": [
            {"name": joint, "kind": "revolute" if revolute else "prismatic", "unit": "rad" if revolute else "m"}
            for joint, revolute in zip(spec.joint_names, spec.revolute, strict=True)
        ],
        "limits": {
            "position_lower": bound(limits.lower),
            "position_upper": bound(limits.upper),
            **{q: bound(getattr(limits, q)) for q in ("velocity", "acceleration", "jerk", "effort")},
        },
        "branches": list(spec.branches),
        "default_branch": spec.default_branch,
        "tool_frame": spec.tool_frame,
        "default_base": np.asarray(spec.default_base.homogeneous).tolist(),
        "placement": spec.placement,
    }


#: Units of each limit, for a revolute and a prismatic joint.
LIMIT_UNITS = {
    "revolute": {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²", "jerk": "rad/s³", "effort": "N·m"},
    "prismatic": {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "jerk": "m/s³", "effort": "N"},
}


def limits_table(name: str, load: ArmLoader = _default_loader) -> dict[str, Any]:
    """The joint limits of arm ``name``, one row per joint (velocity order): ``lower``/``upper`` position,
    ``velocity``, ``acceleration``, ``jerk``, ``effort`` (symmetric bounds ±value; None where no limit is known),
    the joint's ``units``; and ``sources``: where each quantity's values come from (the URDF, the limits file
    loopkin ships for the arm; None: nothing known)."""
    from loopkin.limits import QUANTITIES

    record = arm_record(name, load)
    limits = record["limits"]
    rows = []
    for j, joint in enumerate(record["joints"]):
        row: dict[str, Any] = {"joint": joint["name"], "kind": joint["kind"]}
        row["lower"], row["upper"] = limits["position_lower"][j], limits["position_upper"][j]
        row.update({q: limits[q][j] for q in QUANTITIES[1:]})
        row["units"] = dict(LIMIT_UNITS[joint["kind"]])
        rows.append(row)
    sources = {q: record["limits_source"].get(q) for q in QUANTITIES}
    return {"arm": record["name"], "joints": rows, "sources": sources}


@dataclass(frozen=True)
class LimitsDocument:
    """Limits to merge over an arm's own, in the form :func:`limits_table` gives them (``GET /arms/{name}/limits``):
    ``joints``: rows ``{"joint": NAME, QUANTITY: value, ...}`` with any of ``lower``, ``upper`` (position [rad or
    m]), ``velocity``, ``acceleration``, ``jerk``, ``effort`` (symmetric bounds, > 0, in the joint's units); a
    value that is None means not limited (a limits file's ``inf``), a key that is absent keeps the arm's value, as a
    limits file does. ``kind`` and ``units``, when a row has them (a table sent back as it came), must be the
    joint's. ``sources``: quantity → where its values come from (None: not said). ``arm``, when given, must be the
    arm solved. ``parameter`` names the document in errors (each field as ``limits.joints.2.velocity``)."""

    joints: Sequence[Mapping[str, Any]] = ()
    sources: Mapping[str, str | None] | None = None
    arm: str | None = None
    parameter: str = "limits"

    def table(self, spec: ArmSpec) -> LimitsTable:
        """The :class:`~loopkin.limits.LimitsTable` of this document for arm ``spec``; every field checked (one
        :class:`InvalidInput` naming it and what would be valid)."""
        from loopkin.arms.urdf import UnknownJoint
        from loopkin.limits import FILE_KEYS, QUANTITIES, LimitsTable

        p = self.parameter
        if self.arm is not None and self.arm != spec.name:
            raise InvalidInput(f"{p}.arm", f"is {self.arm!r}, but the request solves {spec.name}",
                               f"{spec.name!r} (or no arm)")  # fmt: skip
        keys = ("joint", "kind", *FILE_KEYS, "units")
        joints: dict[str, dict[str, float]] = {}
        for i, row in enumerate(self.joints):
            where = f"{p}.joints.{i}"
            unknown = sorted(set(row) - set(keys))
            if unknown:
                raise InvalidInput(f"{where}.{unknown[0]}", f"unknown quantity {unknown[0]!r}",
                                   f"keys among {', '.join(keys)}")  # fmt: skip
            name = row.get("joint")
            if name not in spec.joint_names:
                raise UnknownJoint(f"{where}.joint", str(name), spec.joint_names)
            if name in joints:
                raise InvalidInput(f"{where}.joint", f"joint {name} is given twice", "one row per joint")
            kind = "revolute" if spec.revolute[spec.joint_names.index(name)] else "prismatic"
            units = LIMIT_UNITS[kind]
            if row.get("kind", kind) != kind:
                raise InvalidInput(f"{where}.kind", f"is {row['kind']!r}, but {name} is {kind}", f"{kind!r} (or none)")
            if row.get("units", units) != units:
                raise InvalidInput(f"{where}.units", f"are {row['units']!r}, but {name} is {kind}",
                                   f"{units} (or none)")  # fmt: skip
            values: dict[str, float] = {}
            for key in FILE_KEYS:
                if key not in row:
                    continue
                quantity = "position" if key in ("lower", "upper") else key
                value = row[key]
                if value is None:
                    values[key] = -math.inf if key == "lower" else math.inf
                    continue
                bound = key not in ("lower", "upper")
                valid = (f"a finite number > 0 [{units[quantity]}] (null: not limited)" if bound else
                         f"a finite number [{units[quantity]}] (null: not limited)")  # fmt: skip
                if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                    raise InvalidInput(f"{where}.{key}", f"is {value!r}", valid)
                if bound and not value > 0.0:
                    raise InvalidInput(f"{where}.{key}", f"is {value:g}", valid)
                values[key] = float(value)
            joints[str(name)] = values
        sources = {str(k): v for k, v in (self.sources or {}).items() if v is not None}
        unknown = sorted(set(sources) - set(QUANTITIES))
        if unknown:
            raise InvalidInput(f"{p}.sources.{unknown[0]}", f"unknown quantity {unknown[0]!r}",
                               f"quantities among {', '.join(QUANTITIES)}")  # fmt: skip
        return LimitsTable(joints=joints, sources=sources, origin=f"the request's {p}")


def error_fields(error: LoopkinError) -> dict[str, Any]:
    """The parts of ``error`` as plain data: ``kind`` (the class), ``parameter``, ``problem``, ``expected`` (what
    would be valid, or what to do), ``message``; for a failure at one sample also ``sample``, ``t`` [s] and, where
    the error has them, ``arm``, ``quantity``, ``joint``, ``value`` and ``limit``."""
    out: dict[str, Any] = {"kind": type(error).__name__, "parameter": error.parameter}
    if isinstance(error, InvalidInput):
        out["problem"], out["expected"] = error.problem, error.valid
    elif isinstance(error, UnknownName):
        out["problem"] = f"unknown {error.parameter} {error.name!r}"
        out["expected"] = "one of: " + ", ".join(error.available)
        out["available"] = list(error.available)
    else:  # "<parameter>: <problem>; <what to do>"
        text = error.message
        if error.parameter and text.startswith(f"{error.parameter}: "):
            text = text[len(error.parameter) + 2 :]
        problem, _, hint = text.rpartition("; ")
        out["problem"], out["expected"] = (problem, hint) if problem else (text, None)
    if isinstance(error, TrajectoryError):
        out["sample"], out["t"] = error.sample, error.t
    if isinstance(error, JointLimitExceeded):
        out.update(arm=error.arm, quantity=error.quantity, joint=error.joint, value=error.value, limit=error.limit)
    elif isinstance(error, UnreachablePoint):
        out.update(arm=error.arm, quantity="distance outside the workspace", joint=None, value=error.distance,
                   limit=0.0, point=list(error.point))  # fmt: skip
    elif isinstance(error, SingularConfiguration):
        out.update(arm=error.arm, quantity="Jacobian condition number", joint=None, value=error.condition,
                   limit=error.limit)  # fmt: skip
    elif isinstance(error, TrajectoryError) and hasattr(error, "arm"):
        out["arm"] = error.arm
    out["message"] = error.message
    return out
