"""Compatibility shim: the arms now live in :mod:`loopkin.arms` (``base``: ArmSpec/Arm, ``paper``: the paper's three,
``erd``: example-robot-data, ``urdf``: your own, ``registry``: names and loading). Import from here or from there."""

from loopkin.arms.base import MAX_YAW, WORLD_GRAVITY, Arm, ArmSpec, base_pose
from loopkin.arms.paper import ARM_NAMES, PAPER_LENGTHS, TOOL_FRAME, position_limits, urdf_dir
from loopkin.arms.registry import ALL_ARM_NAMES, arm_from_spec, arm_spec, load_arm, parsed_models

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
    "load_arm",
    "parsed_models",
    "position_limits",
    "urdf_dir",
]
