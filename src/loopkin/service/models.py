"""The HTTP request bodies (validated). The response documents are in :mod:`loopkin.service.responses` and its
siblings, one module per room (re-exported here under their old names).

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
from loopkin.fit_grid import FIT_SAMPLES
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX
from loopkin.params import ALL_ARMS, ARM_ALIASES, ARM_NAMES, EXPECTED, ONE_ARM, PARAMS, corner_strategies
from loopkin.service.engine import MAX_SAMPLES  # the schema's bound on fit_samples is the server's (413 beyond)

__all__ = ["EXPECTED"]

_STRICT = ConfigDict(extra="forbid", strict=True)
_FIT_SAMPLES: JsonDict = {**PARAMS["fit_samples"].kind.schema(), "maximum": MAX_SAMPLES}
PAPER_PATH: JsonDict = {
    "B": list(PAPER_B),
    "M": list(PAPER_M),
    "E": list(PAPER_E),
    "delta": PAPER_DELTA,
    "vmax": PAPER_VMAX,
    "dt": DEFAULT_DT,
}
#: The schema of ``corners``: one strategy for every corner, or a list with one per corner (or null: loop).
_CORNERS: JsonDict = {
    "anyOf": [
        {"type": "string", "enum": list(corner_strategies())},
        {"type": "array", "items": {"type": "string", "enum": list(corner_strategies())}, "minItems": 1},
        {"type": "null"},
    ]
}
#: ``arm`` names one arm (its aliases too), or every arm of the paper.
_ONE_ARM: JsonDict = {"enum": [*ARM_NAMES, *ARM_ALIASES]}
_ANY_ARM: JsonDict = {"enum": [*ARM_NAMES, *ARM_ALIASES, ALL_ARMS]}
#: With ``arm: all`` (or no arm, whose default is all) none of the one-arm fields may be given (but as null).
_ALL_ARMS_RULE: JsonDict = {
    "if": {"properties": {"arm": {"const": ALL_ARMS}}},
    "then": {"properties": {name: {"type": "null"} for name in ONE_ARM}},
}


class PathOptions(BaseModel):
    """The loop corner B→M→E and how it is timed and sampled (paper §2). Defaults: the paper's example."""

    model_config = _STRICT

    B: list[float] = PARAMS["B"].field()
    M: list[float] = PARAMS["M"].field()
    E: list[float] = PARAMS["E"].field()
    delta: float | None = PARAMS["delta"].field()
    radius: float | None = PARAMS["radius"].field()
    vmax: float | None = PARAMS["vmax"].field()
    dt: float = PARAMS["dt"].field()
    waypoints: list[list[float]] | None = PARAMS["waypoints"].field()
    corners: str | list[str] | None = PARAMS["corners"].field(default=None, json_schema_extra=_CORNERS)
    tolerance: float | None = PARAMS["tolerance"].field()
    transition: str | None = PARAMS["transition"].field()
    clothoid_length: float | None = PARAMS["clothoid_length"].field()
    jerk_max: float | None = PARAMS["jerk_max"].field()

    def path_request(self) -> api.PlanRequest:
        """The library's request: these fields are :class:`loopkin.api.PlanRequest`'s, name for name."""
        return api.PlanRequest(**{name: getattr(self, name) for name in PathOptions.model_fields})


class _SpeedFields(BaseModel):
    """The speed law (:mod:`loopkin.api.speed`): the paper's (default) or the fastest, with its options."""

    speed_law: str = PARAMS["speed_law"].field()
    corner_speed: float | None = PARAMS["corner_speed"].field()
    corner_hold: float | None = PARAMS["corner_hold"].field()
    tool_speed_max: float | None = PARAMS["tool_speed_max"].field()
    tool_acc_max: float | None = PARAMS["tool_acc_max"].field()

    def speed_request(self) -> api.SpeedRequest:
        return api.SpeedRequest(
            speed_law=self.speed_law,
            corner_speed=self.corner_speed,
            corner_hold=self.corner_hold,
            tool_speed_max=self.tool_speed_max,
            tool_acc_max=self.tool_acc_max,
        )


class PlanBody(PathOptions, _SpeedFields):
    """``POST /plan``: the path options, whether to return the samples, and the speed law (``speed_law: fastest``
    times the path for one ``arm``, on its default base with its own limits)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "samples": False}]})

    samples: bool = Field(default=False, description="also return the sampled motion as columns (no unit: a flag)")
    #: speed_law fastest: the one arm it times the path for, on its default base with its own limits.
    arm: str = PARAMS["arm"].field(json_schema_extra=_ANY_ARM)


_LIMIT = "(null: not limited; absent: the arm's own value)"


class LimitsRow(BaseModel):
    """One joint's row of a limits table, as ``GET /arms/{name}/limits`` gives it; only the values given replace
    the arm's."""

    model_config = _STRICT

    joint: str = Field(description="joint name, one of the arm's (GET /arms/{name}/limits) (no unit)")
    kind: str | None = Field(
        default=None, description='"revolute" or "prismatic": if given, the joint\'s own (no unit)'
    )
    lower: float | None = Field(default=None, description=f"lower position limit [rad or m] {_LIMIT}")
    upper: float | None = Field(default=None, description=f"upper position limit [rad or m] {_LIMIT}")
    velocity: float | None = Field(default=None, description=f"velocity bound ±, > 0 [rad/s or m/s] {_LIMIT}")
    acceleration: float | None = Field(default=None, description=f"acceleration bound ±, > 0 [rad/s² or m/s²] {_LIMIT}")
    jerk: float | None = Field(default=None, description=f"jerk bound ±, > 0 [rad/s³ or m/s³] {_LIMIT}")
    effort: float | None = Field(default=None, description=f"effort bound ±, > 0 [N·m or N] {_LIMIT}")
    units: dict[str, str] | None = Field(
        default=None,
        description="the joint's units as GET /arms/{name}/limits gives them: if given, the joint's own (no unit)",
    )


class LimitsBody(BaseModel):
    """Joint limits merged over the arm's own, per joint and quantity, as ``loopkin solve --limits FILE`` merges a
    limits file: the table of ``GET /arms/{name}/limits`` (sent back whole or in part)."""

    model_config = _STRICT

    arm: str | None = Field(default=None, description="if given, the arm solved (no unit)")
    joints: list[LimitsRow] = Field(default=[], description="one row per joint to change (no unit: a list)")
    sources: dict[str, str | None] | None = Field(
        default=None, description="quantity → where its values come from (no unit; null: not said)"
    )

    def document(self) -> api.LimitsDocument:
        """The library's form: only the fields given (an absent value keeps the arm's; null is not limited)."""
        given = self.model_dump(exclude_unset=True)
        return api.LimitsDocument(joints=given.get("joints", ()), sources=given.get("sources"), arm=self.arm)


class _ArmBody(PathOptions):
    """The path options and one arm (or every arm), on an IK branch and a base."""

    arm: str
    branch: str | None = PARAMS["branch"].field()
    base: list[float] | None
    limits: LimitsBody | None = Field(
        default=None,
        description="joint limits merged over the arm's own, per joint "
        "and quantity (one arm; `loopkin solve --limits FILE`); null: the arm's "
        "own",
    )
    hold: dict[str, float] | None = Field(
        default=None,
        description="redundancy: joint → value [rad or m], the "
        "joints to hold first, in this order, and where (one arm; not the "
        "paper's; `--hold`)",
    )
    home: dict[str, float] | None = Field(
        default=None,
        description="joint → value [rad or m] of the home "
        "configuration, the IK's start; the default base follows it (one arm; "
        "not the paper's; `--home`)",
    )

    def solve_request(self, **options: Any) -> api.SolveRequest:
        """The library's request for this body; ``options`` are the other :class:`loopkin.api.SolveRequest`
        fields this body sets."""
        limits = None if self.limits is None else self.limits.document()
        return api.SolveRequest(
            path=self.path_request(),
            arm=self.arm,
            branch=self.branch,
            base=self.base,
            limits=limits,
            hold=self.hold,
            home=self.home,
            **options,
        )


class _TaskBody(_ArmBody):
    """The path options and one arm with its tool task (IK solver, orientation)."""

    arm: str = PARAMS["arm"].field(
        default=..., json_schema_extra=_ONE_ARM, description="which arm, one of GET /arms or an alias (no unit)"
    )
    base: list[float] | None = PARAMS["base"].field()
    ik: str | None = PARAMS["ik"].field(optional=True)
    orientation: str | None = PARAMS["orientation"].field(optional=True)
    tool_rpy: list[float] | None = PARAMS["tool_rpy"].field()

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(ik=self.ik, orientation=self.orientation, tool_rpy=self.tool_rpy, **options)


class SolveBody(_TaskBody, _SpeedFields):
    """``POST /solve``: the path options and one arm."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{**PAPER_PATH, "arm": "anthropomorphic", "validate": True, "samples": False}]}
    )

    validate_: bool = Field(default=True, alias="validate", description="run the cross-checks (no unit: a flag)")
    samples: bool = Field(default=False, description="also return the joint motion as columns (no unit: a flag)")

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(validate=self.validate_, speed=self.speed_request(), **options)


class FitBody(_TaskBody, _SpeedFields):
    """``POST /fit``: the path options and one arm; the fastest feasible speed along the path (its ``vmax`` does
    not matter: the geometry does)."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{**PAPER_PATH, "arm": "anthropomorphic", "fit_samples": FIT_SAMPLES}]}
    )

    fit_samples: int = PARAMS["fit_samples"].field(json_schema_extra=_FIT_SAMPLES)
    jerk_impulses: str = PARAMS["jerk_impulses"].field()

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(speed=self.speed_request(), **options)


class CompareBody(_TaskBody, _SpeedFields):
    """``POST /compare``: the corner strategies through the corner points (B, M, E or the waypoints), each at its
    own fastest feasible speed and all at ``vmax``, on one arm or every arm (then no one-arm field); with
    ``speed_law: "fastest"`` each also under the time-optimal law (``corner_speed``: loop corners only)."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {**PAPER_PATH, "arm": "all", "fit_samples": FIT_SAMPLES, "strategies": ["loop", "blend", "stop"]}
            ],
            **_ALL_ARMS_RULE,
        }
    )

    arm: str = PARAMS["arm"].field(json_schema_extra=_ANY_ARM)
    corners: str | list[str] | None = PARAMS["corners"].field(
        default=None,
        json_schema_extra={
            "anyOf": [{"type": "null"}],
            "description": "compare plans every strategy itself: `strategies` instead (null only; no unit)",
        },
    )
    transition: str = PARAMS["transition"].field(default="none", json_schema_extra={"enum": ["none"]})
    strategies: list[str] | None = PARAMS["strategies"].field()
    radii: list[float] | None = PARAMS["radii"].field(
        json_schema_extra={
            **PARAMS["radii"].kind.schema(),
            "items": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e6},
        }
    )
    radius_sweep: bool = Field(
        default=False,
        description="add the radius sweep at the default radii, 9 from 0.25 to 4 × the loop's (no unit: a flag)",
    )
    fit_samples: int = PARAMS["fit_samples"].field(json_schema_extra=_FIT_SAMPLES)
    jerk_impulses: str = PARAMS["jerk_impulses"].field()

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(speed=self.speed_request(), **options)


class PlaceBody(_TaskBody):
    """``POST /place``: the path options and one arm; where to put its base (x, y, z and yaw) so that it goes
    fastest along the path (or keeps the most manipulability)."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{**PAPER_PATH, "arm": "scara", "reach": 0.15, "maxiter": 4, "popsize": 3}]}
    )

    objective: str = PARAMS["objective"].field()
    reach: float = PARAMS["reach"].field()
    yaw_range: float = PARAMS["yaw_range"].field()
    seed: int = PARAMS["seed"].field()
    maxiter: int = PARAMS["maxiter"].field()
    popsize: int = PARAMS["popsize"].field()


class ReplayBody(_ArmBody, _SpeedFields):
    """``POST /replay``: the path options and the arms to replay (one arm, or every arm: then no one-arm field)."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{**PAPER_PATH, "arm": "all", "slowdown": 1.0}], **_ALL_ARMS_RULE}
    )

    arm: str = PARAMS["arm"].field(json_schema_extra=_ANY_ARM)
    base: list[float] | None = PARAMS["base"].field(json_schema_extra={**PARAMS["base"].kind.schema(), "maxItems": 4})
    slowdown: float = PARAMS["slowdown"].field(gt=0.0, le=1e6, allow_inf_nan=False)

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(validate=False, speed=self.speed_request(), **options)


class ExportBody(_TaskBody, _SpeedFields):
    """``POST /export``: the path options and one arm; its motion for a controller, as ``loopkin export`` writes
    it: the CSV (``format: csv``, at ``rate``) and the URScript as text, the rosbag2 folder as a zip."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**PAPER_PATH, "arm": "ur5", "format": "urscript"}]})

    format: str = PARAMS["format"].field(default=...)
    rate: float | None = PARAMS["rate"].field()
    start_time: float | None = PARAMS["start_time"].field()
    lookahead_time: float | None = PARAMS["lookahead_time"].field()
    gain: float | None = PARAMS["gain"].field()

    def solve_request(self, **options: Any) -> api.SolveRequest:
        return super().solve_request(speed=self.speed_request(), **options)


# The response documents moved to their own modules, one per room; re-exported here for existing imports.
from loopkin.service.arm_responses import (  # noqa: E402, F401
    ArmLimits,
    ArmRecord,
    JointLimitsRow,
    JointRecord,
    JointUnits,
    LimitSources,
    LimitsTable,
)
from loopkin.service.feasibility_responses import (  # noqa: E402, F401
    Base,
    BindingRecord,
    CompareResponse,
    FastestFitResponse,
    FitResponse,
    PlacementRecord,
    PlaceResponse,
    RadiusSweepRecord,
)
from loopkin.service.motion_responses import (  # noqa: E402, F401
    CheckRecord,
    Geometry,
    Lengths,
    Limits,
    Peak,
    Peaks,
    PlanColumns,
    PlanResponse,
    PolylinePlanResponse,
    SolveColumns,
    SolveResponse,
    Timing,
)
from loopkin.service.responses import ErrorFields, ErrorResponse, Health  # noqa: E402, F401


def example(model: type[BaseModel]) -> dict[str, Any]:
    """The first example body of a request model."""
    extra = model.model_config.get("json_schema_extra")
    assert isinstance(extra, dict)
    examples = extra["examples"]
    assert isinstance(examples, list) and isinstance(examples[0], dict)
    return dict(examples[0])
