"""Serial arms from example-robot-data (5.0.0), one entry each: URDF, tool frame, locked joints, home, redundancy.

Loading goes through the package's loader classes only to find the URDF (``UR3Loader`` for the UR3: in 5.0.0
``load("ur3")`` returns the UR5), then :func:`loopkin.arms.urdf.parse_urdf` parses it once per process.

Default bases, one rule for all: the arm's home configuration (tool z pointing straight down, elbow bent, wrist
away from its singularity — the condition numbers are in the README) puts the tool at the centre C = (0.53, 0.53,
1.0) m of the paper's corner (Table 1) with the tool x axis along B→M, the orientation ``fixed`` asks for there.
The base is that pose turned about the vertical only (gravity stays along the base's -z), so along the corner (at
most 4 cm from C) every joint stays close to its home value, inside its limits and away from singularities.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from loopkin.arms.base import ArmSpec, aimed_base, frame_id
from loopkin.arms.ur_kinematics import home_branches
from loopkin.arms.urdf import parse_urdf

_H = math.pi / 2
_UR_HOME = (0.0, -_H, _H, -_H, -_H, 0.0)  # upper arm up, forearm level, tool down
_UR_HOLD = ("wrist_3_joint", "wrist_2_joint", "wrist_1_joint")


@dataclass(frozen=True)
class _Entry:
    loader: str
    tool_frame: str
    locked: tuple[tuple[str, float], ...]
    home: tuple[float, ...]
    hold: tuple[str, ...]
    analytic: str | None
    note: str
    #: (parent frame, rotation parent_R_tool as roll, pitch, yaw [rad]): a tool frame loopkin adds to the model.
    added_tool: tuple[str, tuple[float, float, float]] | None = None
    #: Path options where the user gives none (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`).
    plan_defaults: tuple[tuple[str, float | str], ...] = ()


_ENTRIES = {
    "ur3": _Entry("UR3Loader", "tool0", (), _UR_HOME, _UR_HOLD, "ur", "Universal Robots UR3"),
    "ur5": _Entry("UR5Loader", "tool0", (), _UR_HOME, _UR_HOLD, "ur", "Universal Robots UR5"),
    "ur10": _Entry("UR10Loader", "tool0", (), _UR_HOME, _UR_HOLD, "ur", "Universal Robots UR10"),
    "panda": _Entry(
        "PandaLoader",
        "panda_hand_tcp",
        (("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)),
        (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
        ("panda_joint3", "panda_joint7", "panda_joint6", "panda_joint5"),
        None,
        "Franka Emika Panda, fingers locked closed (0 m)",
        # Its jerk limits (7500 rad/s³) refuse any jump in acceleration: clothoid transitions; at them `loopkin fit
        # --arm panda --transition clothoid` gives 0.1456 m/s (panda_joint2's acceleration), 0.14 leaves 4 %.
        plan_defaults=(("transition", "clothoid"), ("vmax", 0.14)),
    ),
    "xarm7": _Entry(
        "xArm7Loader",
        "link_eef",
        (),
        (0.0, 0.0, 0.0, _H, 0.0, _H, 0.0),
        ("joint3", "joint7", "joint6", "joint5"),
        None,
        "UFactory xArm7",
    ),
    "kinova": _Entry(
        "KinovaLoader",
        "j2s6s200_end_effector",
        (),
        # Angles (stored as cos/sin for joints 1, 4, 6): the tool-down pose at the corner's centre from the base
        # `loopkin place --arm kinova --reach 0.4 --yaw-range 3.14159 --maxiter 20 --popsize 8 --seed 1` found
        # (README, "Default bases": no base lets the Jaco2 run the loop at 0.25 m/s; this one allows 0.2215 m/s).
        (2.6065, 4.8593, 1.5785, 4.6961, 4.7147, 0.1392),
        ("j2s6s200_joint_6", "j2s6s200_joint_5", "j2s6s200_joint_4"),
        None,
        "Kinova Jaco2 j2s6s200 (continuous joints 1, 4, 6: nq 9, nv 6)",
    ),
    "z1": _Entry(
        "Z1Loader",
        "tool",
        (("jointGripper", 0.0),),
        (0.0, 2.0845, -1.1688, 0.6552, 0.0, 0.0),
        ("joint6", "joint5", "joint4"),
        None,
        "Unitree Z1, gripper joint locked closed (0 rad); tool frame 'tool' = gripperStator with z along its x "
        "(the approach axis)",
        ("gripperStator", (0.0, _H, 0.0)),
    ),
}

#: The example-robot-data arms by name.
ERD_ARM_NAMES = tuple(_ENTRIES)


def urdf_path(loader_name: str) -> tuple[Path, str]:
    """The URDF of example-robot-data's loader class ``loader_name`` and the folder its ``package://`` meshes
    resolve from."""
    from example_robot_data import robots_loader

    loader = getattr(robots_loader, loader_name)
    sub = f"{loader.path}/{loader.urdf_subpath}/{loader.urdf_filename}"
    root = robots_loader.getModelPath(sub)
    # Meshes are package://example-robot-data/robots/...: resolved from the share/ folder two levels up.
    return Path(root) / sub, str(Path(root).parent.parent)


def _snap_quarter_turns(model: pin.Model) -> None:
    """Round rotation entries within 1e-8 of 0 or ±1 in the joint and frame placements to exactly that value. The UR
    URDFs write π/2 as 1.570796325 (1.8e-9 rad short), which moves tool0 by ~1.5e-11 m from the DH chain the closed
    form solves; snapping makes them the same robot (a change far below any manufacturing tolerance)."""

    def snap(placement: pin.SE3) -> pin.SE3:
        R = np.array(placement.rotation)
        for target in (0.0, 1.0, -1.0):
            R[np.abs(R - target) < 1e-8] = target
        return pin.SE3(R, np.array(placement.translation))

    for j in range(model.njoints):
        model.jointPlacements[j] = snap(model.jointPlacements[j])
    for frame in model.frames:
        frame.placement = snap(frame.placement)


@functools.cache
def erd_models(name: str) -> tuple[pin.Model, pin.GeometryModel]:
    """Model and visual geometry of example-robot-data arm ``name`` (locked joints removed; UR placements snapped
    to exact quarter turns), once per process. Read-only: copy before changing."""
    entry = _ENTRIES[name]
    path, root = urdf_path(entry.loader)
    model, visual = parse_urdf(str(path), (root,), entry.locked)
    if entry.analytic == "ur":
        model = pin.Model(model)
        _snap_quarter_turns(model)
    if entry.added_tool is not None:
        parent_name, rpy = entry.added_tool
        model = pin.Model(model)
        parent = model.frames[frame_id(model, parent_name)]
        offset = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.zeros(3))
        model.addFrame(
            pin.Frame(
                entry.tool_frame,
                parent.parentJoint,
                frame_id(model, parent_name),
                parent.placement * offset,
                pin.FrameType.OP_FRAME,
            )
        )
    return model, visual


def configuration(model: pin.Model, angles: tuple[float, ...]) -> tuple[float, ...]:
    """Joint angles (nv,) [rad] as a configuration (nq,): continuous joints as (cos, sin)."""
    q: list[float] = []
    for j in range(1, model.njoints):
        a = angles[model.joints[j].idx_v]
        q.extend((math.cos(a), math.sin(a)) if model.joints[j].nq == 2 else (a,))
    return tuple(q)


@functools.cache
def erd_spec(name: str) -> ArmSpec:
    """The registry entry of example-robot-data arm ``name`` (see the module docstring for its base)."""
    entry = _ENTRIES[name]
    model, _ = erd_models(name)
    home = configuration(model, entry.home)
    default_base, placement = aimed_base(model, frame_id(model, entry.tool_frame), home)
    joint_names = tuple(model.names[j] for j in range(1, model.njoints))
    path, root = urdf_path(entry.loader)
    return ArmSpec(
        name=name,
        urdf_path=path,
        tool_frame=entry.tool_frame,
        joint_names=joint_names,
        revolute=tuple(not model.joints[j].shortname().startswith("JointModelP") for j in range(1, model.njoints)),
        lengths=MappingProxyType({}),
        branches=_branches(name, entry, model, home),
        default_branch=_branches(name, entry, model, home)[0],
        default_base=default_base,
        neutral=home,
        placement=placement,
        source="example-robot-data",
        locked=MappingProxyType(dict(entry.locked)),
        package_dirs=(root,),
        hold_order=entry.hold,
        analytic=entry.analytic,
        default_orientation="fixed" if model.nv >= 6 else "free",
        limits_source="URDF",
        branch_namer=home_branches if entry.analytic == "ur" else None,
        plan_defaults=MappingProxyType(dict(entry.plan_defaults)),
    )


def _branches(name: str, entry: _Entry, model: pin.Model, home: tuple[float, ...]) -> tuple[str, ...]:
    """Branch names, the default (the home's) first. Arms without a closed form have one: "home" (the solution
    continued from the home configuration)."""
    if entry.analytic != "ur":
        return ("home",)
    return home_branches(model, entry.tool_frame, home)
