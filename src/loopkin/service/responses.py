"""The HTTP response documents, for the OpenAPI description and the contract tests: the handlers write their JSON
directly with orjson (:mod:`loopkin.service.app`), and the tests check that it matches these models. Every field
says its unit. The request bodies are in :mod:`loopkin.service.models`.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

_DOC = ConfigDict(extra="forbid")


class Geometry(BaseModel):
    model_config = _DOC
    B: list[float] = Field(description="start point [m]")
    M: list[float] = Field(description="corner point [m]")
    E: list[float] = Field(description="end point [m]")
    O1: list[float] = Field(description="loop centre [m]")
    T1: list[float] = Field(description="where the loop starts, on M→ (B→M extended) [m]")
    T2: list[float] = Field(description="where the loop ends, on the line E–M [m]")
    R: float = Field(description="loop radius [m]")
    delta: float = Field(description="distance M to O1 [m]")
    beta: float = Field(description="loop angle β [rad]")
    beta_b: float = Field(description="start angle β_b of the loop, Eq. (11) [rad]")


class Timing(BaseModel):
    model_config = _DOC
    t_BM: float = Field(description="time on B→M, Eq. (5) [s]")
    t_MT1: float = Field(description="time on M→T1, Eq. (8) [s]")
    t_A: float = Field(description="time on the arc, Eq. (10) [s]")
    t_T2M: float = Field(description="time on T2→M [s]")
    t_ME: float = Field(description="time on M→E [s]")
    p_BM: float = Field(description="coefficient p of the B→M polynomial [m/s⁹]")
    p_ME: float = Field(description="coefficient p of the M→E polynomial [m/s⁹]")
    tau: float = Field(description="time shift of the M→E profile, Eq. (13) [s]")
    t_e: float = Field(description="total time, Eq. (14) [s]")
    t_M1: float = Field(description="first pass through M [s]")
    t_M2: float = Field(description="second pass through M [s]")


class Lengths(BaseModel):
    model_config = _DOC
    BM: float = Field(description="length B→M [m]")
    MT1: float = Field(description="length M→T1 [m]")
    arc: float = Field(description="arc length T1→T2 [m]")
    T2M: float = Field(description="length T2→M [m]")
    ME: float = Field(description="length M→E [m]")
    total: float = Field(description="whole path [m]")


class PlanColumns(BaseModel):
    model_config = _DOC
    segments: list[str] = Field(description="segment names; `segment` holds indices into this list (no unit)")
    t: list[float] = Field(description="(N,) sample times [s]")
    segment: list[int] = Field(description="(N,) segment index of each sample (no unit)")
    position: list[list[float]] = Field(description="(N, 3) tool position, world frame [m]")
    velocity: list[list[float]] = Field(description="(N, 3) tool velocity [m/s]")
    acceleration: list[list[float]] = Field(description="(N, 3) tool acceleration [m/s²]")
    jerk: list[list[float]] = Field(description="(N, 3) tool jerk [m/s³]")
    distance: list[float] = Field(description="(N,) path length travelled since B [m]")


class PlanResponse(BaseModel):
    """Exactly ``loopkin plan --json``, plus ``samples`` when asked for."""

    model_config = _DOC
    geometry: Geometry
    timing: Timing
    lengths: Lengths
    speed_law: dict[str, Any] | None = Field(default=None, description="speed_law fastest only: as in "
                                             "SolveResponse.speed_law (duration [s]: the retimed plan's)")  # fmt: skip
    samples: PlanColumns | None = Field(default=None, description="the samples (only with samples: true)")


class PolylinePlanResponse(BaseModel):
    """``loopkin plan --json`` of a polyline (waypoints, other corner strategies or clothoid transitions)."""

    model_config = _DOC
    waypoints: list[list[float]] = Field(description="the waypoints [m]")
    v_max: float = Field(description="tool speed on loops, blends and constant legs [m/s]")
    transition: str = Field(description='"none" or "clothoid" (no unit)')
    corners: list[dict[str, Any]] = Field(description="per corner: name, waypoint, strategy, point [m], geometry "
                                          "(lengths [m], angles [rad]), passages [s], span [s]")  # fmt: skip
    segments: list[dict[str, Any]] = Field(description="per piece: name, kind, length [m], start/end [m], law, "
                                           "t_start [s], duration [s]")  # fmt: skip
    totals: dict[str, Any] = Field(description="length [m], duration [s], acceleration_jumps [s]")
    speed_law: dict[str, Any] | None = Field(default=None, description="speed_law fastest only: as in "
                                             "SolveResponse.speed_law (duration [s]: the retimed plan's)")  # fmt: skip
    samples: PlanColumns | None = Field(default=None, description="the samples (only with samples: true)")


class CheckRecord(BaseModel):
    model_config = _DOC
    name: str = Field(description="check name (no unit)")
    description: str = Field(description="what is compared (no unit)")
    max_error: float | None = Field(description="largest error [`unit`] (null: not finite)")
    tolerance: float = Field(description="tolerance [`unit`]")
    unit: str = Field(description="unit of max_error and tolerance (no unit itself)")
    passed: bool = Field(description="max_error <= tolerance (no unit)")


class Peak(BaseModel):
    model_config = _DOC
    abs_max: float = Field(description="largest |value| [rad, m per s^k, N·m or N]")
    t: float = Field(description="time of the peak [s]")


class Peaks(BaseModel):
    model_config = _DOC
    q_min: dict[str, float] = Field(description="smallest q per joint [rad or m]")
    q_max: dict[str, float] = Field(description="largest q per joint [rad or m]")
    qd: dict[str, Peak] = Field(description="peak |q̇| per joint [rad/s or m/s]")
    qdd: dict[str, Peak] = Field(description="peak |q̈| per joint [rad/s² or m/s²]")
    tau: dict[str, Peak] = Field(description="peak |τ| per joint [N·m or N]")
    condition_number_max: float = Field(description="largest condition number of the position Jacobian (no unit)")


class Limits(BaseModel):
    model_config = _DOC
    position_lower: dict[str, float] = Field(description="lower position limit per joint [rad or m]")
    position_upper: dict[str, float] = Field(description="upper position limit per joint [rad or m]")
    velocity: dict[str, float] = Field(description="velocity limit per joint [rad/s or m/s]")
    effort: dict[str, float] = Field(description="effort limit per joint [N·m or N]")


class SolveColumns(BaseModel):
    model_config = _DOC
    t: list[float] = Field(description="(N,) sample times [s]")
    q: list[list[float]] = Field(description="(N, nv) joint positions [rad or m]")
    qd: list[list[float]] = Field(description="(N, nv) joint velocities [rad/s or m/s]")
    qdd: list[list[float]] = Field(description="(N, nv) joint accelerations [rad/s² or m/s²]")
    tau: list[list[float]] = Field(description="(N, nv) joint torques or forces [N·m or N]")
    tool: list[list[float]] = Field(description="(N, 3) FK tool position, world frame [m]")


class SolveResponse(BaseModel):
    """Exactly ``loopkin solve --json`` for one arm, plus ``samples`` when asked for."""

    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    urdf: str = Field(
        description="the URDF file's name the model was built from (no unit; its server path only with "
        "GET /health?verbose)"
    )
    tool_frame: str = Field(description="tool frame name (no unit)")
    base: list[list[float]] = Field(description="4×4 world_from_base, row-major [m for the translation]")
    joints: list[str] = Field(description="joint names in q order (no unit)")
    source: str = Field(description='where the arm comes from: "paper", "example-robot-data", "urdf" (no unit)')
    locked: dict[str, float] = Field(description="joints removed from the URDF model, joint → value [rad or m]")
    orientation: dict[str, Any] = Field(
        description='tool task: mode "fixed"/"axis"/"free", target world_R_tool and its rotation vector [rad]'
    )
    ik: str = Field(description='IK solver: "analytic" or "numerical" (no unit)')
    branch: str = Field(description="IK branch followed (no unit)")
    checks: dict[str, CheckRecord] = Field(description="cross-checks by name (empty with validate: false)")
    passed: bool = Field(description="every check passed (no unit)")
    peaks: Peaks
    limits: Limits
    samples: SolveColumns | None = Field(default=None, description="the joint motion (only with samples: true)")
    speed_law: dict[str, Any] | None = Field(default=None, description="speed_law fastest only: name, dt [s] the "
                                             "motion was sampled at, duration [s], corner_speed [m/s], corner_hold "
                                             "[m], tool_speed_max [m/s], tool_acc_max [m/s²] (only when "
                                             "given)")  # fmt: skip


class Base(BaseModel):
    model_config = _DOC
    xyz: list[float] = Field(description="base position, world frame [m]")
    yaw: float | None = Field(description="turn about the vertical axis [rad] (null: not a pure turn about z)")
    option: str | None = Field(description="the same base as the value of `--base` [m, rad] (null: not a pure "
                               "turn about z)")  # fmt: skip
    homogeneous: list[list[float]] = Field(description="4×4 world_from_base, row-major [m for the translation]")


class BindingRecord(BaseModel):
    model_config = _DOC
    joint: str = Field(description="the joint whose limit binds the speed (no unit)")
    quantity: str = Field(description="position, velocity, acceleration, jerk or effort (no unit)")
    t: float | None = Field(description="time of the binding sample at the fitted speed [s]")
    u: float = Field(description="path parameter of the binding sample, v t [m]")
    value: float | None = Field(description="the quantity there, signed [rad or m per s^k, N·m or N]")
    limit: float | None = Field(description="the signed bound it reaches [unit of the quantity]")
    point: list[float] = Field(description="tool position there, world frame [m]")
    impulse: bool | None = Field(default=None, description="a jerk impulse at an acceleration jump (no unit)")
    reason: str | None = Field(default=None, description="why no speed is feasible (no unit; infeasible only)")


class FitResponse(BaseModel):
    """Exactly ``loopkin fit --json`` for one arm."""

    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    base: Base
    v_max: float = Field(description="fastest feasible loop speed [m/s] (0: none is feasible)")
    cycle_time: float | None = Field(description="the path's duration at v_max [s] (null: infeasible)")
    feasible: bool = Field(description="some speed is feasible (no unit)")
    binding: BindingRecord
    utilisation: dict[str, dict[str, float | None]] = Field(description="joint → quantity → peak / limit at v_max "
                                                            "(no unit; null: not limited)")  # fmt: skip
    sampled_v_max: float | None = Field(description="the smallest bound over the samples, before refinement [m/s]")
    accuracy: float = Field(description="relative accuracy of v_max (no unit)")
    samples: int = Field(description="samples along the path (no unit: a count)")
    v_max_ignoring_impulses: float | None = Field(description="the speed the limits allow between the "
                                                  "acceleration jumps when jerk impulses make the path infeasible "
                                                  "[m/s] (else null)")  # fmt: skip
    max_condition: float | None = Field(description="largest condition number of the task Jacobian (no unit)")
    limits_sources: dict[str, str | None] = Field(description="quantity → where its limits come from (no unit)")
    notes: list[str] = Field(description="how jerk was treated (no unit)")
    ik: str = Field(description='IK solver: "analytic" or "numerical" (no unit)')
    orientation: str = Field(description='tool task mode: "fixed", "axis" or "free" (no unit)')


class FastestFitResponse(BaseModel):
    """Exactly ``loopkin fit --speed-law fastest --json`` for one arm."""

    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    speed_law: dict[str, Any] = Field(description="the law and its options, as in SolveResponse.speed_law")
    cycle_time: float = Field(description="the time-optimal law's duration [s]")
    feasible: bool = Field(description="true: an infeasible law is a 422 (no unit)")
    binding: list[dict[str, Any]] = Field(description="each active limit: joint, quantity, limit, stretches "
                                          "[[s0, s1], …] of arc length [m] where it binds")  # fmt: skip
    utilisation: dict[str, dict[str, float | None]] = Field(
        description="joint → quantity → peak / limit over the motion sampled every dt (no unit; null: not limited)"
    )
    tool_speed_peak: float = Field(description="largest tool speed of that motion [m/s]")
    dt: float = Field(description="sample period of the utilisation [s]")


class RadiusSweepRecord(BaseModel):
    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    radius: list[float] = Field(description="(R,) loop radii [m]")
    v_max: list[float | None] = Field(description="(R,) fastest feasible speed at each radius [m/s] (null: none)")
    cycle_time: list[float | None] = Field(description="(R,) cycle time at that speed [s] (null: infeasible)")
    binding: list[str] = Field(description="(R,) the joint and limit that bind it, or why not planned (no unit)")


class CompareResponse(BaseModel):
    """Exactly ``loopkin compare --json``."""

    model_config = _DOC
    common_speed: float = Field(description="the request's vmax, the speed every strategy is also compared at [m/s]")
    rows: list[dict[str, Any]] = Field(description="per arm, strategy and speed (fastest, common): v [m/s], "
                                       "feasible, violation, cycle_time [s], corner_distance [m], passes_corner, "
                                       "max_deviation [m], tool_acceleration [m/s²], tool_jerk [m/s³], "
                                       "acceleration_jumps [m/s²], jumps, per joint joint_acceleration, joint_jerk, "
                                       "joint_acceleration_jumps, torque [SI], energy [J]")  # fmt: skip
    fits: list[dict[str, Any]] = Field(description="per strategy and arm: its `strategy` and the /fit document "
                                       "(v_max [m/s], cycle_time [s], binding, utilisation, …)")  # fmt: skip
    missing: dict[str, str] = Field(description="strategies (on an arm) that could not be planned or followed, "
                                    "and why (no unit)")  # fmt: skip
    radius_sweep: list[RadiusSweepRecord] = Field(description="per arm, the loop's radius sweep (empty unless "
                                                  "asked for) [m, m/s, s]")  # fmt: skip
    speed_law: dict[str, Any] | None = Field(default=None, description="speed_law fastest only: name, dt [s], "
                                             "corner_speed [m/s], corner_hold [m], tool_speed_max [m/s]")  # fmt: skip
    fastest_law: list[dict[str, Any]] | None = Field(default=None, description="speed_law fastest only: per arm "
                                                     "and strategy its `strategy`, the /fit document of the "
                                                     "fastest law (cycle_time [s], binding, …; cycle_time null "
                                                     "where skipped), paper_cycle_time [s] (the paper's law at "
                                                     "its fastest feasible speed; null: none), paper_binding, "
                                                     "ratio (no unit), skipped (why not timed; null: "
                                                     "timed)")  # fmt: skip


class PlacementRecord(BaseModel):
    model_config = _DOC
    xyz: list[float] = Field(description="base position, world frame [m]")
    yaw: float = Field(description="turn about the vertical axis [rad]")
    option: str = Field(description="the same base as `base` / `--base` takes it, x,y,z,yaw [m, rad]")
    score: float = Field(description="the objective there: v_max [m/s] or manipulability [m³…] (0: infeasible)")
    min_manipulability: float | None = Field(description="smallest manipulability along the path [m³ for three "
                                             "revolute joints] (null: not computed)")  # fmt: skip
    fit: FitResponse | None = Field(default=None, description="the full /fit document there (the best and the "
                                    "default placements) [m/s, s]")  # fmt: skip
    reason: str | None = Field(default=None, description="why the score is 0 (no unit)")
    at_edge: list[str] | None = Field(default=None, description="coordinates at the edge of the search box: a "
                                      "larger box may hold a better base (no unit)")  # fmt: skip


class PlaceResponse(BaseModel):
    """Exactly ``loopkin place --json`` for one arm."""

    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    objective: str = Field(description='"vmax" or "manipulability" (no unit)')
    best: list[PlacementRecord] = Field(description="the best placements, best first, each re-fitted in full "
                                        "[m, rad, m/s]")  # fmt: skip
    default: PlacementRecord
    improved: bool = Field(description="the best beats the default base by more than 1e-6 relative (no unit)")
    base: str = Field(description="the best placement as `base` / `--base` takes it, x,y,z,yaw [m, rad]")
    starts: list[PlacementRecord] = Field(description="the local searches' end points, best first [m, rad, m/s]")
    agreeing: int = Field(description="how many of them reached the best score to 1e-3 relative (no unit)")
    bounds: list[list[float]] = Field(description="(4, 2) the box searched: x, y, z [m], yaw [rad]")
    evaluations: int = Field(description="objective calls (no unit: a count)")


class JointUnits(BaseModel):
    model_config = _DOC
    position: str = Field(description='"rad" or "m" (no unit itself)')
    velocity: str = Field(description='"rad/s" or "m/s" (no unit itself)')
    acceleration: str = Field(description='"rad/s²" or "m/s²" (no unit itself)')
    jerk: str = Field(description='"rad/s³" or "m/s³" (no unit itself)')
    effort: str = Field(description='"N·m" or "N" (no unit itself)')


class JointLimitsRow(BaseModel):
    model_config = _DOC
    joint: str = Field(description="joint name (no unit)")
    kind: str = Field(description='"revolute" or "prismatic" (no unit)')
    lower: float | None = Field(description="lower position limit [rad or m] (null: none known)")
    upper: float | None = Field(description="upper position limit [rad or m] (null: none known)")
    velocity: float | None = Field(description="velocity bound ± [rad/s or m/s] (null: none known)")
    acceleration: float | None = Field(description="acceleration bound ± [rad/s² or m/s²] (null: none known)")
    jerk: float | None = Field(description="jerk bound ± [rad/s³ or m/s³] (null: none known)")
    effort: float | None = Field(description="effort bound ± [N·m or N] (null: none known)")
    units: JointUnits


class LimitSources(BaseModel):
    model_config = _DOC
    position: str | None = Field(description="where the position limits come from (no unit; null: nowhere)")
    velocity: str | None = Field(description="where the velocity limits come from (no unit; null: nowhere)")
    acceleration: str | None = Field(description="where the acceleration limits come from (no unit; null: nowhere)")
    jerk: str | None = Field(description="where the jerk limits come from (no unit; null: nowhere)")
    effort: str | None = Field(description="where the effort limits come from (no unit; null: nowhere)")


class LimitsTable(BaseModel):
    """Exactly ``loopkin arms --limits NAME --json``."""

    model_config = _DOC
    arm: str = Field(description="arm name (no unit)")
    joints: list[JointLimitsRow] = Field(description="one row per joint, in q order")
    sources: LimitSources


class JointRecord(BaseModel):
    model_config = _DOC
    name: str = Field(description="joint name (no unit)")
    kind: str = Field(description='"revolute" or "prismatic" (no unit)')
    unit: str = Field(description='unit of its position: "rad" or "m" (no unit itself)')


class ArmLimits(BaseModel):
    model_config = _DOC
    position_lower: list[float | None] = Field(description="(nq,) lower position limits [rad or m] (null: none)")
    position_upper: list[float | None] = Field(description="(nq,) upper position limits [rad or m] (null: none)")
    velocity: list[float | None] = Field(description="(nv,) velocity bounds ± [rad/s or m/s] (null: none)")
    acceleration: list[float | None] = Field(description="(nv,) acceleration bounds ± [rad/s² or m/s²] (null: none)")
    jerk: list[float | None] = Field(description="(nv,) jerk bounds ± [rad/s³ or m/s³] (null: none)")
    effort: list[float | None] = Field(description="(nv,) effort bounds ± [N·m or N] (null: none)")


class ArmRecord(BaseModel):
    """One arm of the registry (``loopkin arms --json``, but ``urdf`` is the file's name only)."""

    model_config = _DOC
    name: str = Field(description="arm name (no unit)")
    source: str = Field(description='where the arm comes from: "paper" or "example-robot-data" (no unit)')
    dof: int = Field(description="degrees of freedom, nv (no unit: a count)")
    nq: int = Field(description="configuration size (no unit: a count)")
    ik: list[str] = Field(description='IK solvers it has: "analytic", "numerical" (no unit)')
    default_orientation: str = Field(description='tool task by default: "fixed", "axis" or "free" (no unit)')
    hold_order: list[str] = Field(description="joints held still first when the task has fewer rows (no unit)")
    held: list[str] = Field(description="joints held by default (no unit)")
    locked: dict[str, float] = Field(description="joints removed from the URDF model, joint → value [rad or m]")
    limits_source: dict[str, str] = Field(description="quantity → where its limits come from (no unit)")
    urdf: str = Field(description="the URDF file's name (no unit; its server path only with GET /health?verbose)")
    joints: list[JointRecord] = Field(description="the joints in q order")
    limits: ArmLimits
    branches: list[str] = Field(description="IK branch names (no unit)")
    default_branch: str = Field(description="the branch followed by default (no unit)")
    tool_frame: str = Field(description="tool frame name (no unit)")
    default_base: list[list[float]] = Field(description="4×4 world_from_base, row-major [m for the translation]")
    placement: str = Field(description="why the default base sits where it does (no unit)")


class Health(BaseModel):
    model_config = _DOC
    status: str = Field(description='"ok" (no unit)')
    version: str = Field(description="loopkin version (no unit)")
    arms_loaded: list[str] = Field(description="arms whose models this worker holds (no unit)")
    pid: int | None = Field(
        default=None, description="process id of the worker that answered (no unit; only with GET /health?verbose)"
    )
    urdf: dict[str, str] | None = Field(
        default=None,
        description="arm → the path of its URDF on the server, for "
        "the arms loaded (no unit; only with GET /health?verbose)",
    )


class ErrorFields(BaseModel):
    """What was wrong, in the same words as the CLI's one-line error; the numbers behind it where there are some."""

    model_config = ConfigDict(extra="allow")
    kind: str = Field(description="error class, e.g. InvalidInput, JointLimitExceeded (no unit)")
    parameter: str | None = Field(description="the request field at fault (no unit)")
    problem: str = Field(description="what is wrong (no unit)")
    expected: str | None = Field(description="what would be valid, or what to do (no unit)")
    message: str = Field(description="the whole one-line message (no unit)")
    quantity: str | None = Field(default=None, description="infeasible motion: the quantity over its limit")
    joint: str | None = Field(default=None, description="infeasible motion: the joint (no unit)")
    t: float | None = Field(default=None, description="infeasible motion: time of the first bad sample [s]")
    sample: int | None = Field(default=None, description="infeasible motion: index of the first bad sample")
    value: float | None = Field(default=None, description="infeasible motion: the value [unit of the quantity]")
    limit: float | None = Field(default=None, description="infeasible motion: the limit [unit of the quantity]")


class ErrorResponse(BaseModel):
    model_config = _DOC
    error: ErrorFields
