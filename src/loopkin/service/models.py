"""The HTTP request bodies (validated). The response documents are in :mod:`loopkin.service.responses` (re-exported
here under their old names).

Types are checked strictly (a number is a JSON number, a flag is ``true``/``false``); the values themselves are
checked by :mod:`loopkin.api`, so that HTTP and the CLI refuse the same inputs in the same words. Every field says
its unit; the examples are the paper's (Table 1, §3).
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field
from pydantic.config import JsonDict

from loopkin import api

_BOUND = "a finite number > 0 [rad or m per s^k, N·m or N] or null (not limited)"
#: What each request field accepts, in the words of the library's errors (for type errors found by pydantic).
EXPECTED = {
    "B": "three numbers x,y,z [m]",
    "M": "three numbers x,y,z [m]",
    "E": "three numbers x,y,z [m]",
    "delta": "a finite number > 0 [m]",
    "radius": "a finite number > 0 [m]",
    "vmax": "a finite number > 0 [m/s]",
    "dt": "a finite number > 0 [s]",
    "samples": "true or false",
    "validate": "true or false",
    "arm": "an arm name (GET /arms)",
    "branch": "an IK branch name of the arm (GET /arms) or null",
    "base": "x,y,z or x,y,z,yaw [m, rad] or null",
    "speed": "a finite number > 0 (slow-down factor)",
    "waypoints": "a list of at least three points [[x, y, z], …] [m] or null",
    "corners": "a strategy for every corner (loop, clothoid_loop, blend, stop) or a list, one per corner",
    "tolerance": "a finite number > 0 [m] or null",
    "transition": "none or clothoid",
    "clothoid_length": "a finite number > 0 [m] or null",
    "jerk_max": "a finite number > 0 [m/s³] or null",
    "ik": "analytic, numerical or null",
    "orientation": "fixed, axis, free or null",
    "tool_rpy": "three angles roll, pitch, yaw [rad] or null",
    "limits": "a limits table as GET /arms/{name}/limits gives it: {joints: [{joint, lower, upper, velocity, "
    "acceleration, jerk, effort}, …], sources} (numbers in the joint's units; null: not limited)",
    "limits.joints.*": "a row's keys among joint, kind, lower, upper, velocity, acceleration, jerk, effort, units",
    "limits.joints.*.joint": "a joint name of the arm (GET /arms/{name}/limits)",
    "limits.joints.*.kind": "the joint's kind, revolute or prismatic, or none",
    "limits.joints.*.units": "the joint's units as GET /arms/{name}/limits gives them, or none",
    **{f"limits.joints.*.{end}": "a finite number [rad or m] or null (not limited)" for end in ("lower", "upper")},
    **{f"limits.joints.*.{q}": _BOUND for q in ("velocity", "acceleration", "jerk", "effort")},
    "limits.sources": "quantity → text, quantities among position, velocity, acceleration, jerk, effort",
    "fit_samples": f"a whole number of at least {api.FIT_MIN_SAMPLES} (samples along the path)",
    "jerk_impulses": "infeasible or ignore",
    "strategies": "a list of corner strategies among loop, clothoid_loop, blend, stop, or null (all)",
    "radii": "a list of 1 to 100 loop radii [m], each a finite number > 0, or null",
    "radius_sweep": "true or false",
    "objective": "vmax or manipulability",
    "reach": "a finite number >= 0 [m]",
    "yaw_range": "a finite number >= 0 [rad]",
    "seed": "a whole number from 0 to 4294967295",
    "maxiter": "a whole number from 1 to 1000",
    "popsize": "a whole number from 1 to 1000",
    "hold": "an object joint → value [rad or m] (held first, in the order given) or null",
    "home": "an object joint → value [rad or m] or null",
}

# Documented only: the count is checked by loopkin.api, in the library's words.
_POINT: JsonDict = {"minItems": 3, "maxItems": 3}
_STRICT = ConfigDict(extra="forbid", strict=True)
PAPER_PATH: JsonDict = {"B": list(api.PAPER_B), "M": list(api.PAPER_M), "E": list(api.PAPER_E),
                        "delta": api.PAPER_DELTA, "vmax": api.PAPER_VMAX, "dt": api.DEFAULT_DT}  # fmt: skip


class PathOptions(BaseModel):
    """The loop corner B→M→E and how it is timed and sampled (paper §2). Defaults: the paper's example."""

    model_config = _STRICT

    B: list[float] = Field(default=list(api.PAPER_B), description="start point B [m], world frame, [x, y, z]",
                           json_schema_extra=_POINT)  # fmt: skip
    M: list[float] = Field(default=list(api.PAPER_M), description="corner point M [m], world frame, [x, y, z]",
                           json_schema_extra=_POINT)  # fmt: skip
    E: list[float] = Field(default=list(api.PAPER_E), description="end point E [m], world frame, [x, y, z]",
                           json_schema_extra=_POINT)  # fmt: skip
    delta: float | None = Field(default=None, description="distance from M to the loop centre O1 [m]; give delta "
                                f"or radius, neither means delta = {api.PAPER_DELTA} m")  # fmt: skip
    radius: float | None = Field(default=None, description="loop radius R [m], instead of delta")
    vmax: float = Field(default=api.PAPER_VMAX, description="loop speed v_max [m/s]")
    dt: float = Field(default=api.DEFAULT_DT, description="sample period [s]; samples at 0, dt, 2 dt, …, t_e")
    waypoints: list[list[float]] | None = Field(default=None, description="a polyline instead of B, M, E: at least "
                                                "three waypoints [[x, y, z], …] [m]")  # fmt: skip
    corners: str | list[str] = Field(default="loop", description="corner strategy (no unit): loop, clothoid_loop, "
                                     "blend or stop, for every corner or a list with one per corner")  # fmt: skip
    tolerance: float | None = Field(default=None, description="blend size: largest distance from the corner point "
                                    "[m] (or radius)")  # fmt: skip
    transition: str = Field(default="none", description='"none" or "clothoid" between straights and arcs of loops '
                            "and blends (no unit)")  # fmt: skip
    clothoid_length: float | None = Field(default=None, description="clothoid length [m] (transition clothoid)")
    jerk_max: float | None = Field(default=None, description="peak jerk on the clothoids [m/s³], instead of "
                                   "clothoid_length")  # fmt: skip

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


def _base(forms: str, most: int) -> Any:
    """The ``base`` field: ``forms`` names the accepted lists, ``most`` their longest length."""
    return Field(default=None, description=f"base position [m] and turn [rad]: {forms}; null: the arm's default base",
                 json_schema_extra={"minItems": 3, "maxItems": most})  # fmt: skip


class _ArmBody(PathOptions):
    """The path options and one arm (or every arm), on an IK branch and a base."""

    arm: str
    branch: str | None = Field(default=None, description="IK branch to keep along the path (no unit; one arm); "
                               "null: the arm's default, the paper's formulas")  # fmt: skip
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

    arm: str = Field(description="arm name, one of GET /arms (no unit)")
    base: list[float] | None = _base("[x, y, z], [x, y, z, yaw] or [x, y, z, roll, pitch, yaw]", 6)
    ik: str | None = Field(default=None, description='IK solver (no unit): "analytic" (the paper\'s arms, UR) or '
                           '"numerical"; null: the arm\'s default')  # fmt: skip
    orientation: str | None = Field(default=None, description='tool orientation task (no unit): "fixed", "axis" '
                                    'or "free"; null: the arm\'s default')  # fmt: skip
    tool_rpy: list[float] | None = Field(default=None, description="target tool orientation roll, pitch, yaw "
                                         "[rad] (orientation fixed or axis)",
                                         json_schema_extra={"minItems": 3, "maxItems": 3})  # fmt: skip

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

    fit_samples: int = Field(default=1500, description="samples along the path for the closed-form bounds (no "
                             "unit: a count; `loopkin fit --samples N`)")  # fmt: skip
    jerk_impulses: str = Field(default="infeasible", description='where the acceleration jumps and a joint has a '
                               'jerk limit (no unit): "infeasible" (no speed is feasible) or "ignore" (the jerk '
                               "limit applies between the jumps only)")  # fmt: skip


class CompareBody(_TaskBody):
    """``POST /compare``: the corner strategies through the corner points (B, M, E or the waypoints), each at its
    own fastest feasible speed and all at ``vmax``, on one arm or every arm."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "all", "fit_samples": 1500,
                                                               "strategies": ["loop", "blend", "stop"]}]})  # fmt: skip

    arm: str = Field(default=api.ALL_ARMS, description=f"arm name, one of GET /arms, or {api.ALL_ARMS!r} for "
                     "the paper's three in one table (no unit)")  # fmt: skip
    strategies: list[str] | None = Field(default=None, description="corner strategies to compare (no unit): "
                                         "loop, clothoid_loop, blend, stop; null: all")  # fmt: skip
    radii: list[float] | None = Field(default=None, description="loop radii [m] for the loop's radius sweep "
                                      "(fastest speed and cycle time against the radius); null: none, unless "
                                      "radius_sweep")  # fmt: skip
    radius_sweep: bool = Field(default=False, description="add the radius sweep at the default radii, 9 from "
                               "0.25 to 4 × the loop's (no unit: a flag)")  # fmt: skip
    fit_samples: int = Field(default=1500, description="samples along the path for the closed-form bounds (no "
                             "unit: a count; `loopkin compare --samples N`)")  # fmt: skip
    jerk_impulses: str = Field(default="infeasible", description='"infeasible" or "ignore", as for /fit (no '
                               "unit)")  # fmt: skip


class PlaceBody(_TaskBody):
    """``POST /place``: the path options and one arm; where to put its base (x, y, z and yaw) so that it goes
    fastest along the path (or keeps the most manipulability)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "scara", "reach": 0.15,
                                                               "maxiter": 4, "popsize": 3}]})  # fmt: skip

    objective: str = Field(default="vmax", description='what to maximise (no unit): "vmax", the fastest feasible '
                           'speed, or "manipulability", the smallest along the path')  # fmt: skip
    reach: float = Field(default=0.15, description="search x, y, z within this distance of `base` or the arm's "
                         "default base [m]")  # fmt: skip
    yaw_range: float = Field(default=math.pi / 2, description="search yaw within this angle of the base's [rad]")
    seed: int = Field(default=0, description="seed of the differential evolution (no unit)")
    maxiter: int = Field(default=12, description="generations of the differential evolution (no unit: a count)")
    popsize: int = Field(default=6, description="population per searched dimension (no unit: a count)")


class ReplayBody(_ArmBody):
    """``POST /replay``: the path options and the arms to replay."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "all", "speed": 1.0}]})

    arm: str = Field(default=api.ALL_ARMS, description=f"arm name, one of GET /arms, or {api.ALL_ARMS!r} for "
                     "every arm side by side (no unit)")  # fmt: skip
    base: list[float] | None = _base("[x, y, z] or [x, y, z, yaw] (one arm)", 4)
    speed: float = Field(default=1.0, description="play K times slower than real time (no unit: a factor)")

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(validate=False, **options)


# The response documents moved to loopkin.service.responses; re-exported here for existing imports.
from loopkin.service.responses import (  # noqa: E402, F401
    ArmLimits,
    ArmRecord,
    Base,
    BindingRecord,
    CheckRecord,
    CompareResponse,
    ErrorFields,
    ErrorResponse,
    FitResponse,
    Geometry,
    Health,
    JointLimitsRow,
    JointRecord,
    JointUnits,
    Lengths,
    Limits,
    LimitSources,
    LimitsTable,
    Peak,
    Peaks,
    PlacementRecord,
    PlaceResponse,
    PlanColumns,
    PlanResponse,
    PolylinePlanResponse,
    RadiusSweepRecord,
    SolveColumns,
    SolveResponse,
    Timing,
)


def example(model: type[BaseModel]) -> dict[str, Any]:
    """The first example body of a request model."""
    extra = model.model_config.get("json_schema_extra")
    assert isinstance(extra, dict)
    examples = extra["examples"]
    assert isinstance(examples, list) and isinstance(examples[0], dict)
    return dict(examples[0])
