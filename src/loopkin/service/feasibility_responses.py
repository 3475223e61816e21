"""The response documents of the feasibility room (:mod:`loopkin.service.routes.feasibility`): ``POST /fit`` (the
fastest feasible speed and what binds it, or the fastest law), ``POST /compare`` (the strategies side by side, the
radius sweep) and ``POST /place`` (the best base placements). Every field says its unit.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from loopkin.service.responses import DOCUMENT


class Base(BaseModel):
    model_config = DOCUMENT
    xyz: list[float] = Field(description="base position, world frame [m]")
    yaw: float | None = Field(description="turn about the vertical axis [rad] (null: not a pure turn about z)")
    option: str | None = Field(
        description="the same base as the value of `--base` [m, rad] (null: not a pure turn about z)"
    )
    homogeneous: list[list[float]] = Field(description="4×4 world_from_base, row-major [m for the translation]")


class BindingRecord(BaseModel):
    model_config = DOCUMENT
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

    model_config = DOCUMENT
    arm: str = Field(description="arm name (no unit)")
    base: Base
    v_max: float = Field(description="fastest feasible loop speed [m/s] (0: none is feasible)")
    cycle_time: float | None = Field(description="the path's duration at v_max [s] (null: infeasible)")
    feasible: bool = Field(description="some speed is feasible (no unit)")
    binding: BindingRecord
    utilisation: dict[str, dict[str, float | None]] = Field(
        description="joint → quantity → peak / limit at v_max (no unit; null: not limited)"
    )
    sampled_v_max: float | None = Field(description="the smallest bound over the samples, before refinement [m/s]")
    accuracy: float = Field(description="relative accuracy of v_max (no unit)")
    samples: int = Field(description="samples along the path (no unit: a count)")
    v_max_ignoring_impulses: float | None = Field(
        description="the speed the limits allow between the "
        "acceleration jumps when jerk impulses make the path infeasible "
        "[m/s] (else null)"
    )
    max_condition: float | None = Field(description="largest condition number of the task Jacobian (no unit)")
    limits_sources: dict[str, str | None] = Field(description="quantity → where its limits come from (no unit)")
    notes: list[str] = Field(description="how jerk was treated (no unit)")
    ik: str = Field(description='IK solver: "analytic" or "numerical" (no unit)')
    orientation: str = Field(description='tool task mode: "fixed", "axis" or "free" (no unit)')


class FastestFitResponse(BaseModel):
    """Exactly ``loopkin fit --speed-law fastest --json`` for one arm."""

    model_config = DOCUMENT
    arm: str = Field(description="arm name (no unit)")
    speed_law: dict[str, Any] = Field(description="the law and its options, as in SolveResponse.speed_law")
    cycle_time: float = Field(description="the time-optimal law's duration [s]")
    feasible: bool = Field(description="true: an infeasible law is a 422 (no unit)")
    binding: list[dict[str, Any]] = Field(
        description="each active limit: joint, quantity, limit, stretches "
        "[[s0, s1], …] of arc length [m] where it binds"
    )
    utilisation: dict[str, dict[str, float | None]] = Field(
        description="joint → quantity → peak / limit over the motion sampled every dt (no unit; null: not limited)"
    )
    tool_speed_peak: float = Field(description="largest tool speed of that motion [m/s]")
    dt: float = Field(description="sample period of the utilisation [s]")


class RadiusSweepRecord(BaseModel):
    model_config = DOCUMENT
    arm: str = Field(description="arm name (no unit)")
    radius: list[float] = Field(description="(R,) loop radii [m]")
    v_max: list[float | None] = Field(description="(R,) fastest feasible speed at each radius [m/s] (null: none)")
    cycle_time: list[float | None] = Field(description="(R,) cycle time at that speed [s] (null: infeasible)")
    binding: list[str] = Field(description="(R,) the joint and limit that bind it, or why not planned (no unit)")


class CompareResponse(BaseModel):
    """Exactly ``loopkin compare --json``."""

    model_config = DOCUMENT
    common_speed: float = Field(description="the request's vmax, the speed every strategy is also compared at [m/s]")
    rows: list[dict[str, Any]] = Field(
        description="per arm, strategy and speed (fastest, common): v [m/s], "
        "feasible, violation, cycle_time [s], corner_distance [m], passes_corner, "
        "max_deviation [m], tool_acceleration [m/s²], tool_jerk [m/s³], "
        "acceleration_jumps [m/s²], jumps, per joint joint_acceleration, joint_jerk, "
        "joint_acceleration_jumps, torque [SI], energy [J]"
    )
    fits: list[dict[str, Any]] = Field(
        description="per strategy and arm: its `strategy` and the /fit document "
        "(v_max [m/s], cycle_time [s], binding, utilisation, …)"
    )
    missing: dict[str, str] = Field(
        description="strategies (on an arm) that could not be planned or followed, and why (no unit)"
    )
    radius_sweep: list[RadiusSweepRecord] = Field(
        description="per arm, the loop's radius sweep (empty unless asked for) [m, m/s, s]"
    )
    speed_law: dict[str, Any] | None = Field(
        default=None,
        description="speed_law fastest only: name, dt [s], corner_speed [m/s], corner_hold [m], tool_speed_max [m/s]",
    )
    fastest_law: list[dict[str, Any]] | None = Field(
        default=None,
        description="speed_law fastest only: per arm "
        "and strategy its `strategy`, the /fit document of the "
        "fastest law (cycle_time [s], binding, …; cycle_time null "
        "where skipped), paper_cycle_time [s] (the paper's law at "
        "its fastest feasible speed; null: none), paper_binding, "
        "ratio (no unit), skipped (why not timed; null: "
        "timed)",
    )


class PlacementRecord(BaseModel):
    model_config = DOCUMENT
    xyz: list[float] = Field(description="base position, world frame [m]")
    yaw: float = Field(description="turn about the vertical axis [rad]")
    option: str = Field(description="the same base as `base` / `--base` takes it, x,y,z,yaw [m, rad]")
    score: float = Field(description="the objective there: v_max [m/s] or manipulability [m³…] (0: infeasible)")
    min_manipulability: float | None = Field(
        description="smallest manipulability along the path [m³ for three revolute joints] (null: not computed)"
    )
    fit: FitResponse | None = Field(
        default=None, description="the full /fit document there (the best and the default placements) [m/s, s]"
    )
    reason: str | None = Field(default=None, description="why the score is 0 (no unit)")
    at_edge: list[str] | None = Field(
        default=None,
        description="coordinates at the edge of the search box: a larger box may hold a better base (no unit)",
    )


class PlaceResponse(BaseModel):
    """Exactly ``loopkin place --json`` for one arm."""

    model_config = DOCUMENT
    arm: str = Field(description="arm name (no unit)")
    objective: str = Field(description='"vmax" or "manipulability" (no unit)')
    best: list[PlacementRecord] = Field(
        description="the best placements, best first, each re-fitted in full [m, rad, m/s]"
    )
    default: PlacementRecord
    improved: bool = Field(description="the best beats the default base by more than 1e-6 relative (no unit)")
    base: str = Field(description="the best placement as `base` / `--base` takes it, x,y,z,yaw [m, rad]")
    starts: list[PlacementRecord] = Field(description="the local searches' end points, best first [m, rad, m/s]")
    agreeing: int = Field(description="how many of them reached the best score to 1e-3 relative (no unit)")
    bounds: list[list[float]] = Field(description="(4, 2) the box searched: x, y, z [m], yaw [rad]")
    evaluations: int = Field(description="objective calls (no unit: a count)")
