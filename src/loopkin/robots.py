"""The front door to the arms: every arm by name, its registry entry, loading it on a base.

``from loopkin.robots import load_arm`` is the import the README and the rest of loopkin use; the pieces live in
:mod:`loopkin.arms` (``base``: :class:`ArmSpec` / :class:`Arm`, ``paper``: the paper's three, ``erd``:
example-robot-data, ``urdf``: your own, ``registry``: names and loading). Each arm's IK families are found by
:mod:`loopkin.ik.registry`.

Example
-------
>>> from loopkin.robots import load_arm
>>> load_arm("scara").nq
3
"""

from loopkin.arms.base import MAX_YAW, WORLD_GRAVITY, Arm, ArmSpec, base_pose, base_pose_rpy
from loopkin.arms.paper import ARM_NAMES, PAPER_LENGTHS, TOOL_FRAME, position_limits, urdf_dir
from loopkin.arms.registry import ALL_ARM_NAMES, arm_from_spec, arm_spec, load_arm, parsed_models, with_home
from loopkin.arms.urdf import load_urdf_arm, urdf_spec

__all__ = [
    "ALL_ARM_NAMES",
    "ARM_NAMES",
    "MAX_YAW",
    "PAPER_LENGTHS",
    "TOOL_FRAME",
    "WORLD_GRAVITY",
    "Arm",
    "ArmSpec",
    "arm_from_spec",
    "arm_spec",
    "base_pose",
    "base_pose_rpy",
    "load_arm",
    "load_urdf_arm",
    "parsed_models",
    "position_limits",
    "urdf_dir",
    "urdf_spec",
    "with_home",
]
