"""The arm registry: every arm by name (the paper's three, the example-robot-data arms) and your own URDF, each one
:class:`~loopkin.arms.base.ArmSpec`; :func:`load_arm` gives an :class:`~loopkin.arms.base.Arm` on a base."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from loopkin.arms import erd
from loopkin.arms.base import WORLD_GRAVITY, Arm, ArmSpec, _check_base
from loopkin.arms.paper import ARM_NAMES, _parsed, _spec
from loopkin.arms.urdf import frame_id, parse_urdf
from loopkin.errors import UnknownArm

#: Every arm by name: the paper's three, then example-robot-data's.
ALL_ARM_NAMES = ARM_NAMES + erd.ERD_ARM_NAMES


def arm_spec(name: str) -> ArmSpec:
    """The registry entry of arm ``name``; :class:`UnknownArm` lists the valid names."""
    if name in erd.ERD_ARM_NAMES:
        return erd.erd_spec(name)
    if name not in ARM_NAMES:
        raise UnknownArm("arm", str(name), ALL_ARM_NAMES)
    return _spec(name)


def parsed_models(spec: ArmSpec) -> tuple[pin.Model, pin.GeometryModel]:
    """The parsed (cached, read-only) model and visual geometry of ``spec``'s arm."""
    if spec.source == "paper":
        return _parsed(spec.name)
    if spec.source == "example-robot-data":
        return erd.erd_models(spec.name)
    return parse_urdf(str(spec.urdf_path), spec.package_dirs, tuple(spec.locked.items()))


def load_arm(name: str, base: pin.SE3 | None = None, *, limits: Path | str | None = None) -> Arm:
    """Load arm ``name`` mounted on ``base`` (world_from_base; default: the arm's ``default_base``), with the
    limits of an extra limits file ``limits`` (TOML, :mod:`loopkin.limits`) merged over its own.

    The URDF is parsed once per process; every call returns fresh copies of the models, safe to modify.
    Raises :class:`UnknownArm` for a bad name and :class:`UnknownFrame` if the URDF lacks the tool frame.
    """
    return arm_from_spec(arm_spec(name), base, limits=limits)


def arm_from_spec(spec: ArmSpec, base: pin.SE3 | None = None, *, limits: Path | str | None = None) -> Arm:
    """:func:`load_arm` for any registry entry (the paper's arms, example-robot-data, your own URDF)."""
    placed = _check_base(spec.default_base if base is None else base)
    parsed_model, parsed_visual = parsed_models(spec)
    model = pin.Model(parsed_model)
    gravity_base = placed.rotation.T @ WORLD_GRAVITY
    model.gravity = pin.Motion(gravity_base, np.zeros(3))
    arm = Arm(
        spec=spec,
        model=model,
        visual_model=pin.GeometryModel(parsed_visual),
        tool_frame_id=frame_id(model, spec.tool_frame),
        base=placed,
        limits_file=None if limits is None else Path(limits),
    )
    if limits is not None:
        _ = arm.limits  # read the file now: a bad file is an error of load_arm, not of a later stage
    return arm
