"""The response documents of the registry room (:mod:`loopkin.service.routes.arms`): ``GET /arms`` and
``GET /arms/{name}`` (an arm: its joints, limits, branches, tool frame and base) and ``GET /arms/{name}/limits`` (the
table of joint limits and where they come from). Every field says its unit.
"""

from __future__ import annotations

from pydantic import BaseModel, Field

from loopkin.service.responses import DOCUMENT


class JointUnits(BaseModel):
    model_config = DOCUMENT
    position: str = Field(description='"rad" or "m" (no unit itself)')
    velocity: str = Field(description='"rad/s" or "m/s" (no unit itself)')
    acceleration: str = Field(description='"rad/s²" or "m/s²" (no unit itself)')
    jerk: str = Field(description='"rad/s³" or "m/s³" (no unit itself)')
    effort: str = Field(description='"N·m" or "N" (no unit itself)')


class JointLimitsRow(BaseModel):
    model_config = DOCUMENT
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
    model_config = DOCUMENT
    position: str | None = Field(description="where the position limits come from (no unit; null: nowhere)")
    velocity: str | None = Field(description="where the velocity limits come from (no unit; null: nowhere)")
    acceleration: str | None = Field(description="where the acceleration limits come from (no unit; null: nowhere)")
    jerk: str | None = Field(description="where the jerk limits come from (no unit; null: nowhere)")
    effort: str | None = Field(description="where the effort limits come from (no unit; null: nowhere)")


class LimitsTable(BaseModel):
    """Exactly ``loopkin arms --limits NAME --json``."""

    model_config = DOCUMENT
    arm: str = Field(description="arm name (no unit)")
    joints: list[JointLimitsRow] = Field(description="one row per joint, in q order")
    sources: LimitSources


class JointRecord(BaseModel):
    model_config = DOCUMENT
    name: str = Field(description="joint name (no unit)")
    kind: str = Field(description='"revolute" or "prismatic" (no unit)')
    unit: str = Field(description='unit of its position: "rad" or "m" (no unit itself)')


class ArmLimits(BaseModel):
    model_config = DOCUMENT
    position_lower: list[float | None] = Field(description="(nq,) lower position limits [rad or m] (null: none)")
    position_upper: list[float | None] = Field(description="(nq,) upper position limits [rad or m] (null: none)")
    velocity: list[float | None] = Field(description="(nv,) velocity bounds ± [rad/s or m/s] (null: none)")
    acceleration: list[float | None] = Field(description="(nv,) acceleration bounds ± [rad/s² or m/s²] (null: none)")
    jerk: list[float | None] = Field(description="(nv,) jerk bounds ± [rad/s³ or m/s³] (null: none)")
    effort: list[float | None] = Field(description="(nv,) effort bounds ± [N·m or N] (null: none)")


class ArmRecord(BaseModel):
    """One arm of the registry (``loopkin arms --json``, but ``urdf`` is the file's name only)."""

    model_config = DOCUMENT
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
