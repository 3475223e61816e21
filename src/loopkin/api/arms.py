"""The arms a request may name, and what the registry knows about each: its record (joints, limits, IK branches,
default base) and its joint-limits table, as ``loopkin arms --json`` and ``GET /arms`` give them."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.inputs import FloatArray

if TYPE_CHECKING:
    import pinocchio as pin

    from loopkin.robots import Arm


#: How a front end obtains an arm: ``load(name, base)`` with ``base`` world_from_base or None (the default base).
ArmLoader = Callable[[str, "pin.SE3 | None"], "Arm"]


def default_loader(name: str, base: pin.SE3 | None) -> Arm:
    from loopkin.robots import load_arm

    return load_arm(name, base)


def arm_names() -> tuple[str, ...]:
    """The arms :data:`ALL_ARMS` solves side by side: the paper's three."""
    from loopkin.robots import ARM_NAMES

    return tuple(ARM_NAMES)


def registry_names() -> tuple[str, ...]:
    """Every name ``arm`` may take besides :data:`ALL_ARMS`: the paper's three and the example-robot-data arms."""
    from loopkin.robots import ALL_ARM_NAMES

    return tuple(ALL_ARM_NAMES)


def arm_record(name: str, load: ArmLoader = default_loader) -> dict[str, Any]:
    """What the registry knows about arm ``name``: joints (kind, unit), limits, IK branches, tool frame, default
    base (4×4 world_from_base, row-major) and why it sits there. Unknown limits (``inf``) are None."""
    arm = load(name, None)
    spec, limits = arm.spec, arm.limits

    def bound(values: FloatArray) -> list[float | None]:
        return [float(v) if math.isfinite(v) else None for v in values]

    return {
        "name": spec.name,
        "source": spec.source,
        "dof": int(arm.model.nv),
        "nq": int(arm.model.nq),
        "ik": list(spec.ik_solvers),
        "default_orientation": spec.default_orientation,
        "hold_order": list(spec.hold_order),
        "held": list(spec.held),
        "locked": {str(k): float(v) for k, v in spec.locked.items()},
        "limits_source": dict(limits.sources),
        "urdf": str(spec.urdf_path),
        "joints": [
            {"name": joint, "kind": "revolute" if revolute else "prismatic", "unit": "rad" if revolute else "m"}
            for joint, revolute in zip(spec.joint_names, spec.revolute, strict=True)
        ],
        "limits": {
            "position_lower": bound(limits.lower),
            "position_upper": bound(limits.upper),
            **{q: bound(getattr(limits, q)) for q in ("velocity", "acceleration", "jerk", "effort")},
        },
        "branches": list(spec.branches),
        "default_branch": spec.default_branch,
        "tool_frame": spec.tool_frame,
        "default_base": np.asarray(spec.default_base.homogeneous).tolist(),
        "placement": spec.placement,
    }


#: Units of each limit, for a revolute and a prismatic joint.
LIMIT_UNITS = {
    "revolute": {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²", "jerk": "rad/s³", "effort": "N·m"},
    "prismatic": {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "jerk": "m/s³", "effort": "N"},
}


def limits_table(name: str, load: ArmLoader = default_loader) -> dict[str, Any]:
    """The joint limits of arm ``name``, one row per joint (velocity order): ``lower``/``upper`` position,
    ``velocity``, ``acceleration``, ``jerk``, ``effort`` (symmetric bounds ±value; None where no limit is known),
    the joint's ``units``; and ``sources``: where each quantity's values come from (the URDF, the limits file
    loopkin ships for the arm; None: nothing known)."""
    from loopkin.limits import QUANTITIES

    record = arm_record(name, load)
    limits = record["limits"]
    rows = []
    for j, joint in enumerate(record["joints"]):
        row: dict[str, Any] = {"joint": joint["name"], "kind": joint["kind"]}
        row["lower"], row["upper"] = limits["position_lower"][j], limits["position_upper"][j]
        row.update({q: limits[q][j] for q in QUANTITIES[1:]})
        row["units"] = dict(LIMIT_UNITS[joint["kind"]])
        rows.append(row)
    sources = {q: record["limits_source"].get(q) for q in QUANTITIES}
    return {"arm": record["name"], "joints": rows, "sources": sources}
