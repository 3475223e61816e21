"""The arm registry: every arm by name (the paper's three, the example-robot-data arms) and your own URDF, each one
:class:`~loopkin.arms.base.ArmSpec`; :func:`load_arm` gives an :class:`~loopkin.arms.base.Arm` on a base."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from loopkin.arms import erd
from loopkin.arms.base import Arm, ArmSpec, aimed_base, build_arm, frame_id
from loopkin.arms.paper import ARM_NAMES, paper_models, paper_spec
from loopkin.arms.urdf import UnknownJoint, parse_urdf
from loopkin.errors import InvalidInput, UnknownArm
from loopkin.limits import LimitsTable

#: Every arm by name: the paper's three, then example-robot-data's.
ALL_ARM_NAMES = ARM_NAMES + erd.ERD_ARM_NAMES


def arm_spec(name: str) -> ArmSpec:
    """The registry entry of arm ``name``; :class:`UnknownArm` lists the valid names."""
    if name in erd.ERD_ARM_NAMES:
        return erd.erd_spec(name)
    if name not in ARM_NAMES:
        raise UnknownArm("arm", str(name), ALL_ARM_NAMES)
    return paper_spec(name)


#: How each source's arms are parsed: ``ArmSpec.source`` → (spec → (model, visual geometry)), cached, read-only.
MODEL_SOURCES: Mapping[str, Callable[[ArmSpec], tuple[pin.Model, pin.GeometryModel]]] = MappingProxyType(
    {
        "paper": lambda spec: paper_models(spec.name),
        "example-robot-data": lambda spec: erd.erd_models(spec.name),
        "urdf": lambda spec: parse_urdf(str(spec.urdf_path), spec.package_dirs, tuple(spec.locked.items())),
    }
)


def parsed_models(spec: ArmSpec) -> tuple[pin.Model, pin.GeometryModel]:
    """The parsed (cached, read-only) model and visual geometry of ``spec``'s arm (:data:`MODEL_SOURCES`)."""
    return MODEL_SOURCES[spec.source](spec)


def load_arm(name: str, base: pin.SE3 | None = None, *, limits: Path | str | LimitsTable | None = None) -> Arm:
    """Load an arm of the registry, mounted on its default base or on ``base``.

    The URDF is parsed once per process; every call returns fresh copies of the models, safe to modify.

    Parameters
    ----------
    name : str
        A registry name: ``anthropomorphic``, ``scara``, ``cartesian`` (the paper's), ``ur3``, ``ur5``, ``ur10``,
        ``panda``, ``xarm7``, ``kinova``, ``z1`` (``loopkin arms`` lists them).
    base : pinocchio.SE3, optional
        world_from_base placement [m, rad]; default the arm's ``default_base`` (the corner in its workspace).
    limits : path, str or LimitsTable, optional
        An extra limits file (TOML, see :mod:`loopkin.limits`) or a table already read, merged over the arm's own
        limits per joint and quantity.

    Returns
    -------
    Arm
        The Pinocchio model and data, tool frame, base, limits and IK solvers of the arm.

    Raises
    ------
    UnknownArm
        For a name not in the registry (the message lists the names).
    UnknownFrame
        If the URDF lacks the tool frame.

    Examples
    --------
    >>> from loopkin.robots import load_arm
    >>> scara = load_arm("scara")
    >>> scara.model.nq, scara.spec.default_orientation
    (3, 'free')
    """
    return arm_from_spec(arm_spec(name), base, limits=limits)


def arm_from_spec(spec: ArmSpec, base: pin.SE3 | None = None, *, limits: Path | str | LimitsTable | None = None) -> Arm:
    """:func:`load_arm` for any registry entry (the paper's arms, example-robot-data, your own URDF)."""
    return build_arm(spec, parsed_models(spec), base, limits=limits)


def with_home(
    spec: ArmSpec, home: Mapping[str, float] | None = None, hold: Mapping[str, float] | None = None
) -> ArmSpec:
    """``spec`` with some joints of its home configuration set (``home``: joint → value [rad or m], continuous
    joints as angles) and the redundancy rule told which joints to hold and where (``hold``: joint → value; these
    are held first, in the order given, at that value, then the arm's own hold list fills what the task leaves).

    The default base follows the new home by the arm's rule (:func:`~loopkin.arms.base.aimed_base`: the home puts
    the tool at the corner's centre); pass a base to keep one fixed. The paper's three arms solve in closed form and
    have no joint to hold: :class:`InvalidInput`. An unknown joint is :class:`UnknownJoint` (listing the joints), a
    value outside the joint's position limits :class:`InvalidInput` (naming them).
    """
    if not home and not hold:
        return spec
    given = {"home": dict(home or {}), "hold": dict(hold or {})}
    first = "hold" if given["hold"] else "home"
    if spec.source == "paper":
        raise InvalidInput(
            first,
            f"{spec.name} is one of the paper's arms: closed-form IK, no joint to hold",
            "hold and home with an example-robot-data arm or your own urdf",
        )
    model, _ = parsed_models(spec)
    names = spec.joint_names
    q = np.array(spec.neutral, dtype=float)
    for parameter, values in given.items():
        for name, value in values.items():
            if name not in names:
                raise UnknownJoint(parameter, str(name), names)
            joint = model.joints[model.getJointId(name)]
            value = float(value)
            unit = "rad" if spec.revolute[names.index(name)] else "m"
            if not math.isfinite(value):
                raise InvalidInput(parameter, f"{name}={value!r} is not finite", f"{name}=VALUE, a number [{unit}]")
            if joint.nq == 2:  # continuous: cos, sin
                q[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
                continue
            lo, hi = float(model.lowerPositionLimit[joint.idx_q]), float(model.upperPositionLimit[joint.idx_q])
            if not lo <= value <= hi:
                raise InvalidInput(
                    parameter,
                    f"{name}={value:g} is outside the joint's position limits [{lo:g}, {hi:g}] {unit}",
                    f"{name}=VALUE within [{lo:g}, {hi:g}]",
                )
            q[joint.idx_q] = value
    for name in set(given["home"]) & set(given["hold"]):
        if given["home"][name] != given["hold"][name]:
            raise InvalidInput(
                "hold",
                f"{name} is given home {given['home'][name]:g} and hold {given['hold'][name]:g}",
                "one value per joint (a held joint is held at its home value)",
            )
    held = tuple(given["hold"])
    order = held + tuple(n for n in spec.hold_order if n not in held)
    base, placement = aimed_base(model, frame_id(model, spec.tool_frame), q)
    branches, default_branch = spec.branches, spec.default_branch
    if spec.branch_namer is not None:
        named = spec.branch_namer(model, spec.tool_frame, tuple(float(v) for v in q))
        default_branch = named[0]
        branches = (default_branch, *(b for b in spec.branches if b != default_branch))
    return dataclasses.replace(
        spec,
        neutral=tuple(float(v) for v in q),
        hold_order=order,
        held=held,
        default_base=base,
        placement=placement + " (home set by home/hold)",
        branches=branches,
        default_branch=default_branch,
    )
