"""The HTTP request bodies (validated) and response documents (for the OpenAPI description only: the handlers
write their JSON directly with orjson, and the contract tests check that it matches these models).

Every request field is made from its row of the parameter table (:mod:`loopkin.params`): its default, its
description with the unit, and what the schema says of it (bounds, choices, list lengths), so that what the server
refuses the schema forbids. Types are checked strictly here (a number is a JSON number, a flag is
``true``/``false``); the values themselves are checked by :mod:`loopkin.api`, so that HTTP and the CLI refuse the
same inputs in the same words. The examples are the paper's (Table 1, §3).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field
from pydantic.config import JsonDict

from loopkin import api
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX
from loopkin.params import ALL_ARMS, ARM_ALIASES, ARM_NAMES, EXPECTED, ONE_ARM, PARAMS, corner_strategies

__all__ = ["EXPECTED"]

_STRICT = ConfigDict(extra="forbid", strict=True)
#: The most samples one request may ask for (loopkin.service.app.MAX_SAMPLES; a test holds them equal): the
#: schema's bound on ``fit_samples``, which the server answers with 413 beyond.
MAX_SAMPLES = 100_000
_FIT_SAMPLES: JsonDict = {**PARAMS["fit_samples"].kind.schema(), "maximum": MAX_SAMPLES}
PAPER_PATH: JsonDict = {"B": list(PAPER_B), "M": list(PAPER_M), "E": list(PAPER_E), "delta": PAPER_DELTA,
                        "vmax": PAPER_VMAX, "dt": DEFAULT_DT}  # fmt: skip
#: The schema of ``corners``: one strategy for every corner, or a list with one per corner (or null: loop).
_CORNERS: JsonDict = {"anyOf": [{"type": "string", "enum": list(corner_strategies())},
                                {"type": "array", "items": {"type": "string", "enum": list(corner_strategies())},
                                 "minItems": 1},
                                {"type": "null"}]}  # fmt: skip
#: ``arm`` names one arm (its aliases too), or every arm of the paper.
_ONE_ARM: JsonDict = {"enum": [*ARM_NAMES, *ARM_ALIASES]}
_ANY_ARM: JsonDict = {"enum": [*ARM_NAMES, *ARM_ALIASES, ALL_ARMS]}
#: With ``arm: all`` (or no arm, whose default is all) none of the one-arm fields may be given (but as null).
_ALL_ARMS_RULE: JsonDict = {"if": {"properties": {"arm": {"const": ALL_ARMS}}},
                            "then": {"properties": {name: {"type": "null"} for name in ONE_ARM}}}  # fmt: skip


class PathOptions(BaseModel):
    """The loop corner B→M→E and how it is timed and sampled (paper §2). Defaults: the paper's example."""

    model_config = _STRICT

    B: list[float] = PARAMS["B"].field()
    M: list[float] = PARAMS["M"].field()
    E: list[float] = PARAMS["E"].field()
    delta: float | None = PARAMS["delta"].field()
    radius: float | None = PARAMS["radius"].field()
    vmax: float = PARAMS["vmax"].field()
    dt: float = PARAMS["dt"].field()
    waypoints: list[list[float]] | None = PARAMS["waypoints"].field()
    corners: str | list[str] | None = PARAMS["corners"].field(default=None, json_schema_extra=_CORNERS)
    tolerance: float | None = PARAMS["tolerance"].field()
    transition: str = PARAMS["transition"].field()
    clothoid_length: float | None = PARAMS["clothoid_length"].field()
    jerk_max: float | None = PARAMS["jerk_max"].field()

    def path_request(self) -> api.PlanRequest:
        """The library's request: these fields are :class:`loopkin.api.PlanRequest`'s, name for name."""
        return api.PlanRequest(**{name: getattr(self, name) for name in PathOptions.model_fields})


class PlanBody(PathOptions):
    """``POST /plan``: the path options, and whether to return the samples."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "samples": False}]})

    samples: bool = Field(default=False, description="also return the sampled motion as columns (no unit: a flag)")


_LIMIT = "(null: not limited; absent: the arm's own value)"


class LimitsRow(BaseModel):
    """One joint's row of a limits table, as ``GET /arms/{name}/limits`` gives it; only the values given replace
    the arm's."""

    model_config = _STRICT

    joint: str = Field(description="joint name, one of the arm's (GET /arms/{name}/limits) (no unit)")
    kind: str | None = Field(default=None, description='"revolute" or "prismatic": if given, the joint\'s own '
                             "(no unit)")  # fmt: skip
    lower: float | None = Field(default=None, description=f"lower position limit [rad or m] {_LIMIT}")
    upper: float | None = Field(default=None, description=f"upper position limit [rad or m] {_LIMIT}")
    velocity: float | None = Field(default=None, description=f"velocity bound ±, > 0 [rad/s or m/s] {_LIMIT}")
    acceleration: float | None = Field(default=None, description=f"acceleration bound ±, > 0 [rad/s² or m/s²] "
                                       f"{_LIMIT}")  # fmt: skip
    jerk: float | None = Field(default=None, description=f"jerk bound ±, > 0 [rad/s³ or m/s³] {_LIMIT}")
    effort: float | None = Field(default=None, description=f"effort bound ±, > 0 [N·m or N] {_LIMIT}")
    units: dict[str, str] | None = Field(default=None, description="the joint's units as GET /arms/{name}/limits "
                                         "gives them: if given, the joint's own (no unit)")  # fmt: skip


class LimitsBody(BaseModel):
    """Joint limits merged over the arm's own, per joint and quantity, as ``loopkin solve --limits FILE`` merges a
    limits file: the table of ``GET /arms/{name}/limits`` (sent back whole or in part)."""

    model_config = _STRICT

    arm: str | None = Field(default=None, description="if given, the arm solved (no unit)")
    joints: list[LimitsRow] = Field(default=[], description="one row per joint to change (no unit: a list)")
    sources: dict[str, str | None] | None = Field(default=None, description="quantity → where its values come "
                                                  "from (no unit; null: not said)")  # fmt: skip

    def document(self) -> api.LimitsDocument:
        """The library's form: only the fields given (an absent value keeps the arm's; null is not limited)."""
        given = self.model_dump(exclude_unset=True)
        return api.LimitsDocument(joints=given.get("joints", ()), sources=given.get("sources"), arm=self.arm)


class _ArmBody(PathOptions):
    """The path options and one arm (or every arm), on an IK branch and a base."""

    arm: str
    branch: str | None = PARAMS["branch"].field()
    base: list[float] | None
    limits: LimitsBody | None = Field(default=None, description="joint limits merged over the arm's own, per joint "
                                      "and quantity (one arm; `loopkin solve --limits FILE`); null: the arm's "
                                      "own")  # fmt: skip
    hold: dict[str, float] | None = Field(default=None, description="redundancy: joint → value [rad or m], the "
                                          "joints to hold first, in this order, and where (one arm; not the "
                                          "paper's; `--hold`)")  # fmt: skip
    home: dict[str, float] | None = Field(default=None, description="joint → value [rad or m] of the home "
                                          "configuration, the IK's start; the default base follows it (one arm; "
                                          "not the paper's; `--home`)")  # fmt: skip

    def solve_request(self, **options: Any) -> api.SolveRequest:
        """The library's request for this body; ``options`` are the other :class:`loopkin.api.SolveRequest`
        fields this body sets."""
        limits = None if self.limits is None else self.limits.document()
        return api.SolveRequest(path=self.path_request(), arm=self.arm, branch=self.branch, base=self.base,
                                limits=limits, hold=self.hold, home=self.home, **options)  # fmt: skip


class _TaskBody(_ArmBody):
    """The path options and one arm with its tool task (IK solver, orientation)."""

    arm: str = PARAMS["arm"].field(default=..., json_schema_extra=_ONE_ARM, description="which arm, one of GET "
                                   "/arms or an alias (no unit)")  # fmt: skip
    base: list[float] | None = PARAMS["base"].field()
    ik: str | None = PARAMS["ik"].field(optional=True)
    orientation: str | None = PARAMS["orientation"].field(optional=True)
    tool_rpy: list[float] | None = PARAMS["tool_rpy"].field()

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(ik=self.ik, orientation=self.orientation, tool_rpy=self.tool_rpy, **options)


class SolveBody(_TaskBody):
    """``POST /solve``: the path options and one arm."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "anthropomorphic",
                                                               "validate": True, "samples": False}]})  # fmt: skip

    validate_: bool = Field(default=True, alias="validate", description="run the cross-checks (no unit: a flag)")
    samples: bool = Field(default=False, description="also return the joint motion as columns (no unit: a flag)")

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(validate=self.validate_, **options)


class FitBody(_TaskBody):
    """``POST /fit``: the path options and one arm; the fastest feasible speed along the path (its ``vmax`` does
    not matter: the geometry does)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "anthropomorphic",
                                                               "fit_samples": 1500}]})  # fmt: skip

    fit_samples: int = PARAMS["fit_samples"].field(json_schema_extra=_FIT_SAMPLES)
    jerk_impulses: str = PARAMS["jerk_impulses"].field()


class CompareBody(_TaskBody):
    """``POST /compare``: the corner strategies through the corner points (B, M, E or the waypoints), each at its
    own fastest feasible speed and all at ``vmax``, on one arm or every arm (then no one-arm field)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "all", "fit_samples": 1500,
                                                               "strategies": ["loop", "blend", "stop"]}],
                                                 **_ALL_ARMS_RULE})  # fmt: skip

    arm: str = PARAMS["arm"].field(json_schema_extra=_ANY_ARM)
    corners: str | list[str] | None = PARAMS["corners"].field(default=None, json_schema_extra={
        "anyOf": [{"type": "null"}], "description": "compare plans every strategy itself: `strategies` instead (null "
        "only; no unit)"})  # fmt: skip
    transition: str = PARAMS["transition"].field(json_schema_extra={"enum": ["none"]})
    strategies: list[str] | None = PARAMS["strategies"].field()
    radii: list[float] | None = PARAMS["radii"].field(json_schema_extra={**PARAMS["radii"].kind.schema(), "items": {
        "type": "number", "exclusiveMinimum": 0.0, "maximum": 1e6}})  # fmt: skip
    radius_sweep: bool = Field(default=False, description="add the radius sweep at the default radii, 9 from "
                               "0.25 to 4 × the loop's (no unit: a flag)")  # fmt: skip
    fit_samples: int = PARAMS["fit_samples"].field(json_schema_extra=_FIT_SAMPLES)
    jerk_impulses: str = PARAMS["jerk_impulses"].field()


class PlaceBody(_TaskBody):
    """``POST /place``: the path options and one arm; where to put its base (x, y, z and yaw) so that it goes
    fastest along the path (or keeps the most manipulability)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "scara", "reach": 0.15,
                                                               "maxiter": 4, "popsize": 3}]})  # fmt: skip

    objective: str = PARAMS["objective"].field()
    reach: float = PARAMS["reach"].field()
    yaw_range: float = PARAMS["yaw_range"].field()
    seed: int = PARAMS["seed"].field()
    maxiter: int = PARAMS["maxiter"].field()
    popsize: int = PARAMS["popsize"].field()


class ReplayBody(_ArmBody):
    """``POST /replay``: the path options and the arms to replay (one arm, or every arm: then no one-arm field)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "all", "slowdown": 1.0}],
                                                 **_ALL_ARMS_RULE})  # fmt: skip

    arm: str = PARAMS["arm"].field(json_schema_extra=_ANY_ARM)
    base: list[float] | None = PARAMS["base"].field(json_schema_extra={**PARAMS["base"].kind.schema(), "maxItems": 4})
    slowdown: float = PARAMS["slowdown"].field(gt=0.0, le=1e6, allow_inf_nan=False)

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(validate=False, **options)


class ExportBody(_TaskBody):
    """``POST /export``: the path options and one arm; its motion for a controller, as ``loopkin export`` writes
    it: the CSV (``format: csv``, at ``rate``) and the URScript as text, the rosbag2 folder as a zip."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "ur5", "format": "urscript"}]})

    format: str = PARAMS["format"].field(default=...)
    rate: float | None = PARAMS["rate"].field()
    start_time: float | None = PARAMS["start_time"].field()
    lookahead_time: float | None = PARAMS["lookahead_time"].field()
    gain: float | None = PARAMS["gain"].field()


# ---------------------------------------------------------------------------------------------------------------
# Responses (documentation and contract tests)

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
    urdf: str = Field(description="URDF file the model was built from (no unit)")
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


class Health(BaseModel):
    model_config = _DOC
    status: str = Field(description='"ok" (no unit)')
    version: str = Field(description="loopkin version (no unit)")
    arms_loaded: list[str] = Field(description="arms whose models this worker holds (no unit)")
    pid: int = Field(description="process id of the worker that answered (no unit)")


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


def example(model: type[BaseModel]) -> dict[str, Any]:
    """The first example body of a request model."""
    extra = model.model_config.get("json_schema_extra")
    assert isinstance(extra, dict)
    examples = extra["examples"]
    assert isinstance(examples, list) and isinstance(examples[0], dict)
    return dict(examples[0])
