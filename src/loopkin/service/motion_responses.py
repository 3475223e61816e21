"""The response documents of the motion room (:mod:`loopkin.service.routes.motion`): ``POST /plan`` (the paper's
loop or a polyline: geometry, timing, lengths and the sampled tool path) and ``POST /solve`` (one arm's joint motion:
cross-checks, peaks, limits and the sampled joint motion). Every field says its unit.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from loopkin.service.responses import DOCUMENT


class Geometry(BaseModel):
    model_config = DOCUMENT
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
    model_config = DOCUMENT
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
    model_config = DOCUMENT
    BM: float = Field(description="length B→M [m]")
    MT1: float = Field(description="length M→T1 [m]")
    arc: float = Field(description="arc length T1→T2 [m]")
    T2M: float = Field(description="length T2→M [m]")
    ME: float = Field(description="length M→E [m]")
    total: float = Field(description="whole path [m]")


class PlanColumns(BaseModel):
    model_config = DOCUMENT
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

    model_config = DOCUMENT
    geometry: Geometry
    timing: Timing
    lengths: Lengths
    speed_law: dict[str, Any] | None = Field(
        default=None,
        description="speed_law fastest only: as in SolveResponse.speed_law (duration [s]: the retimed plan's)",
    )
    samples: PlanColumns | None = Field(default=None, description="the samples (only with samples: true)")


class PolylinePlanResponse(BaseModel):
    """``loopkin plan --json`` of a polyline (waypoints, other corner strategies or clothoid transitions)."""

    model_config = DOCUMENT
    waypoints: list[list[float]] = Field(description="the waypoints [m]")
    v_max: float = Field(description="tool speed on loops, blends and constant legs [m/s]")
    transition: str = Field(description='"none" or "clothoid" (no unit)')
    corners: list[dict[str, Any]] = Field(
        description="per corner: name, waypoint, strategy, point [m], geometry "
        "(lengths [m], angles [rad]), passages [s], span [s]"
    )
    segments: list[dict[str, Any]] = Field(
        description="per piece: name, kind, length [m], start/end [m], law, t_start [s], duration [s]"
    )
    totals: dict[str, Any] = Field(description="length [m], duration [s], acceleration_jumps [s]")
    speed_law: dict[str, Any] | None = Field(
        default=None,
        description="speed_law fastest only: as in SolveResponse.speed_law (duration [s]: the retimed plan's)",
    )
    samples: PlanColumns | None = Field(default=None, description="the samples (only with samples: true)")


class CheckRecord(BaseModel):
    model_config = DOCUMENT
    name: str = Field(description="check name (no unit)")
    description: str = Field(description="what is compared (no unit)")
    max_error: float | None = Field(description="largest error [`unit`] (null: not finite)")
    tolerance: float = Field(description="tolerance [`unit`]")
    unit: str = Field(description="unit of max_error and tolerance (no unit itself)")
    passed: bool = Field(description="max_error <= tolerance (no unit)")


class Peak(BaseModel):
    model_config = DOCUMENT
    abs_max: float = Field(description="largest |value| [rad, m per s^k, N·m or N]")
    t: float = Field(description="time of the peak [s]")


class Peaks(BaseModel):
    model_config = DOCUMENT
    q_min: dict[str, float] = Field(description="smallest q per joint [rad or m]")
    q_max: dict[str, float] = Field(description="largest q per joint [rad or m]")
    qd: dict[str, Peak] = Field(description="peak |q̇| per joint [rad/s or m/s]")
    qdd: dict[str, Peak] = Field(description="peak |q̈| per joint [rad/s² or m/s²]")
    tau: dict[str, Peak] = Field(description="peak |τ| per joint [N·m or N]")
    condition_number_max: float = Field(description="largest condition number of the position Jacobian (no unit)")


class Limits(BaseModel):
    model_config = DOCUMENT
    position_lower: dict[str, float] = Field(description="lower position limit per joint [rad or m]")
    position_upper: dict[str, float] = Field(description="upper position limit per joint [rad or m]")
    velocity: dict[str, float] = Field(description="velocity limit per joint [rad/s or m/s]")
    effort: dict[str, float] = Field(description="effort limit per joint [N·m or N]")


class SolveColumns(BaseModel):
    model_config = DOCUMENT
    t: list[float] = Field(description="(N,) sample times [s]")
    q: list[list[float]] = Field(description="(N, nv) joint positions [rad or m]")
    qd: list[list[float]] = Field(description="(N, nv) joint velocities [rad/s or m/s]")
    qdd: list[list[float]] = Field(description="(N, nv) joint accelerations [rad/s² or m/s²]")
    tau: list[list[float]] = Field(description="(N, nv) joint torques or forces [N·m or N]")
    tool: list[list[float]] = Field(description="(N, 3) FK tool position, world frame [m]")


class SolveResponse(BaseModel):
    """Exactly ``loopkin solve --json`` for one arm, plus ``samples`` when asked for."""

    model_config = DOCUMENT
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
    speed_law: dict[str, Any] | None = Field(
        default=None,
        description="speed_law fastest only: name, dt [s] the "
        "motion was sampled at, duration [s], corner_speed [m/s], corner_hold "
        "[m], tool_speed_max [m/s], tool_acc_max [m/s²] (only when "
        "given)",
    )
