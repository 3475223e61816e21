"""What every arm is: :class:`ArmSpec` (the registry entry: URDF, tool frame, base, home, branches, redundancy,
IK solvers) and :class:`Arm` (a loaded arm: its own model copy, tool frame id and base placement)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput, UnknownFrame
from loopkin.inputs import FloatArray, as_number, as_point
from loopkin.limits import JointLimits, LimitsTable, arm_limits

#: Gravity in the world frame [m/s²] (z up).
WORLD_GRAVITY = np.array([0.0, 0.0, -9.81])


#: The largest base yaw accepted [rad]: a few turns either way; beyond, cos/sin lose digits for no purpose.
MAX_YAW = 100.0


def base_pose(position: Any, yaw: float = 0.0) -> pin.SE3:
    """world_from_base for a base at ``position`` (3,) [m] turned by ``yaw`` [rad] about the vertical (z) axis."""
    p = as_point("base", position)
    yaw = as_number("base", yaw, "rad")
    if abs(yaw) > MAX_YAW:
        raise InvalidInput("base", f"yaw {yaw!r} is out of range", f"an angle within ±{MAX_YAW:g} rad")
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(rotation, p)


#: Centre of the paper's corner (Table 1) [m] and the heading of B→M [rad] that the default bases aim at.
PAPER_CENTRE = (0.53, 0.53, 1.0)
PAPER_HEADING = math.atan2(0.53 - 0.5, 0.54 - 0.5)


def aimed_base(model: pin.Model, frame_id: int, home: Any) -> tuple[pin.SE3, str]:
    """The default base of an arm beyond the paper's: turned about z only, placed so that the ``home``
    configuration (nq,) puts the tool frame at :data:`PAPER_CENTRE` with its x axis along :data:`PAPER_HEADING`
    (B→M). Returns world_from_base and the sentence saying so."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(home, dtype=float))
    tool = data.oMf[frame_id]
    p, x = np.array(tool.translation), np.array(tool.rotation[:, 0])
    yaw = PAPER_HEADING - math.atan2(x[1], x[0])
    c, s = math.cos(yaw), math.sin(yaw)
    position = np.array(PAPER_CENTRE) - np.array([c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
    placement = (
        f"Base at ({position[0]:.4f}, {position[1]:.4f}, {position[2]:.4f}) m, turned {math.degrees(yaw):.2f}° "
        f"about z: the home pose puts the tool at the corner's centre {PAPER_CENTRE} m with its x axis along B→M."
    )
    return base_pose(position, yaw), placement


def base_pose_rpy(position: Any, rpy: Any) -> pin.SE3:
    """world_from_base for a base at ``position`` (3,) [m] turned by roll, pitch, yaw ``rpy`` (3,) [rad]
    (R = Rz(yaw) Ry(pitch) Rx(roll)); gravity stays the world's (the arm's model gets it in the base frame)."""
    p = as_point("base", position)
    angles = [as_number("base", a, "rad") for a in rpy]
    if len(angles) != 3 or max(abs(a) for a in angles) > MAX_YAW:
        raise InvalidInput("base", f"roll, pitch, yaw {rpy!r}", f"three angles within ±{MAX_YAW:g} rad")
    return pin.SE3(pin.rpy.rpyToMatrix(*angles), p)


@dataclass(frozen=True)
class ArmSpec:
    """What the registry knows about an arm before its URDF is parsed.

    ``joint_names``: the URDF joints in ``q`` order; ``revolute``: which of them are angles [rad] (the others are
    lengths [m]); ``lengths``: the paper's link lengths [m]; ``branches``: the IK branch names, ``default_branch``
    the one the paper's formulas give; ``default_base``: world_from_base (treat as read-only, copy before
    changing); ``neutral``: a non-singular home configuration (nq,) inside the limits, a cold start for numerical
    IK; ``placement``: why the default base sits where it does; ``hold_order``: the joints the redundancy rule holds
    at their home values, first first; ``held``: those of them the user named (all must be held, see
    :func:`loopkin.robots.with_home`); ``branch_namer``: where the branches depend on the home (the UR family),
    ``(model, tool_frame, home) -> branch names``, the home's branch first (:func:`loopkin.robots.with_home` asks it
    again for a new home); None where they do not; ``plan_defaults``: path options (``vmax`` [m/s], ``transition``)
    used for this arm where the user gives none, because the paper's defaults exceed its limits (the Panda's jerk
    limit refuses the paper's acceleration jumps).
    """

    name: str
    urdf_path: Path
    tool_frame: str
    joint_names: tuple[str, ...]
    revolute: tuple[bool, ...]
    lengths: Mapping[str, float]
    branches: tuple[str, ...]
    default_branch: str
    default_base: pin.SE3
    neutral: tuple[float, ...]
    placement: str
    source: str = "paper"
    locked: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    package_dirs: tuple[str, ...] = ()
    hold_order: tuple[str, ...] = ()
    held: tuple[str, ...] = ()
    analytic: str | None = "paper"
    default_orientation: str = "free"
    limits_source: str = "URDF"
    branch_namer: Callable[[pin.Model, str, tuple[float, ...]], tuple[str, ...]] | None = None
    plan_defaults: Mapping[str, float | str] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def nq(self) -> int:
        return len(self.neutral)

    @property
    def spec(self) -> ArmSpec:
        """This entry itself: an :class:`Arm` and its entry both answer ``spec`` (for functions that take either)."""
        return self

    @property
    def ik_solvers(self) -> tuple[str, ...]:
        """The IK solvers the arm has: "analytic" where it has a closed form, and always "numerical"."""
        return ("analytic", "numerical") if self.analytic else ("numerical",)


@dataclass(frozen=True)
class Arm:
    """A loaded arm: its own copy of the Pinocchio models, the tool frame id and the base placement.

    ``base`` is world_from_base; ``model.gravity`` is the world gravity (0, 0, -9.81) m/s² expressed in the base
    frame, so RNEA on ``model`` gives the torques of the arm mounted on ``base``.
    """

    spec: ArmSpec
    model: pin.Model
    visual_model: pin.GeometryModel
    tool_frame_id: int
    base: pin.SE3
    #: Limits merged over the arm's own: a limits file, or a table already read (:mod:`loopkin.limits`).
    extra_limits: Path | LimitsTable | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.spec.joint_names

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @functools.cached_property
    def limits(self) -> JointLimits:
        """The joint limits every consumer reads (limit check, fit, figures, service): the URDF's, merged with the
        limits file loopkin ships for the arm and then with ``extra_limits`` (see :mod:`loopkin.limits`)."""
        # Your own URDF gets no shipped file, whatever its name (a "panda.urdf" of yours is not Franka's Panda).
        shipped = "" if self.spec.source == "urdf" else self.spec.name
        return arm_limits(shipped, self.model, self.joint_names, self.extra_limits)

    @property
    def base_rotation(self) -> FloatArray:
        """(3, 3) rotation world_from_base."""
        return np.array(self.base.rotation, dtype=float)

    @property
    def base_translation(self) -> FloatArray:
        """(3,) position of the base origin in the world frame [m]."""
        return np.array(self.base.translation, dtype=float)

    @property
    def lower(self) -> FloatArray:
        """(nq,) lower joint position limits [rad or m]."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> FloatArray:
        """(nq,) upper joint position limits [rad or m]."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    def to_base(self, points_world: Any) -> FloatArray:
        """Express points (N, 3) [m] given in the world frame in the base frame."""
        p = np.asarray(points_world, dtype=float)
        return np.asarray((p - self.base_translation) @ self.base_rotation, dtype=float)

    def to_world(self, points_base: Any) -> FloatArray:
        """Express points (N, 3) [m] given in the base frame in the world frame."""
        p = np.asarray(points_base, dtype=float)
        return np.asarray(p @ self.base_rotation.T + self.base_translation, dtype=float)


def validate_base(base: Any) -> pin.SE3:
    """A copy of ``base`` (world_from_base) after checking it is a finite proper rigid transform;
    :class:`InvalidInput` (parameter ``base``) otherwise."""
    if not isinstance(base, pin.SE3):
        raise InvalidInput("base", f"got {type(base).__name__}", "a pinocchio.SE3 world_from_base")
    rotation = np.asarray(base.rotation)
    translation = np.asarray(base.translation)
    if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(translation))):
        raise InvalidInput("base", "the pose is not finite", "a finite pinocchio.SE3")
    # 1e-9: a rotation built from floats is orthonormal to ~1e-15; anything worse was not meant as a rotation.
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) or np.linalg.det(rotation) < 0.0:
        raise InvalidInput("base", "the rotation is not a proper rotation matrix", "R with RᵀR = I, det R = 1")
    return pin.SE3(base)


def frame_id(model: pin.Model, name: str) -> int:
    """Index of frame ``name`` (a link, else any frame of that name); :class:`UnknownFrame` lists the links."""
    if model.existFrame(name, pin.FrameType.BODY):
        return int(model.getFrameId(name, pin.FrameType.BODY))
    if model.existFrame(name):
        return int(model.getFrameId(name))
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    raise UnknownFrame("tool_frame", name, links)


def build_arm(
    spec: ArmSpec,
    parsed: tuple[pin.Model, pin.GeometryModel],
    base: pin.SE3 | None = None,
    *,
    limits: Path | str | LimitsTable | None = None,
) -> Arm:
    """The :class:`Arm` of ``spec`` on ``base`` (world_from_base; default ``spec.default_base``) from its parsed
    (read-only) model and visual geometry ``parsed``: fresh copies of both, gravity expressed in the base frame,
    the extra ``limits`` (a limits file or a table) read now so that a bad file is an error of loading.

    Raises :class:`InvalidInput` for a bad base and :class:`UnknownFrame` if the model lacks the tool frame.
    """
    placed = validate_base(spec.default_base if base is None else base)
    model = pin.Model(parsed[0])
    model.gravity = pin.Motion(placed.rotation.T @ WORLD_GRAVITY, np.zeros(3))
    arm = Arm(
        spec=spec,
        model=model,
        visual_model=pin.GeometryModel(parsed[1]),
        tool_frame_id=frame_id(model, spec.tool_frame),
        base=placed,
        extra_limits=limits if limits is None or isinstance(limits, LimitsTable) else Path(limits),
    )
    if limits is not None:
        _ = arm.limits  # read the file now: a bad file is an error of load_arm, not of a later stage
    return arm
