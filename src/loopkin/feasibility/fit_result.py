"""What :func:`~loopkin.feasibility.fit.fit` answers: the fastest feasible speed of one arm on one path
(:class:`Fit`), the limit that binds it (:class:`Binding`), and their JSON records (``loopkin fit --json``, the
service's ``/fit``), with :func:`json_number` (inf as null) and :func:`base_record` (a base as ``--base`` takes it)
that the other feasibility records use too."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits


@dataclass(frozen=True)
class Binding:
    """The limit that binds the fitted speed: ``joint``, ``quantity``, time ``t`` [s] at that speed, ``u`` = v t [m],
    ``value`` (signed, at that speed) and ``limit`` (the signed bound it reaches), tool ``point`` (3,) [m].
    ``impulse`` is true when it is a jerk impulse at an acceleration jump (``value`` is then the jump in q̈)."""

    joint: str
    quantity: str
    t: float
    u: float
    value: float
    limit: float
    point: FloatArray
    impulse: bool = False
    reason: str = ""

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "joint": self.joint,
            "quantity": self.quantity,
            "t": json_number(self.t),
            "u": self.u,
            "value": json_number(self.value),
            "limit": json_number(self.limit),
            "point": self.point.tolist(),
        }
        if self.impulse:
            out["impulse"] = True
        if self.reason:
            out["reason"] = self.reason
        return out


def json_number(x: float) -> float | None:
    """JSON has no inf: unbounded or undefined numbers are null."""
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Fit:
    """The fastest feasible speed of one arm on one path.

    ``v_max`` [m/s] (0 when no speed is feasible: ``feasible`` false, ``binding.reason`` says why); ``cycle_time``
    [s] the path's duration at ``v_max`` (inf when infeasible); ``binding`` the limit that binds it;
    ``utilisation`` joint → quantity → peak / limit at ``v_max`` (position: the largest |q − centre| / half-range;
    None where the limit is infinite); ``sampled_v_max`` the minimum over the samples before refinement (the
    refinement found the true minimum between samples, ``sampled_v_max ≥ v_max``); ``accuracy`` the relative
    accuracy of ``v_max``; ``v_max_ignoring_impulses`` the speed the limits allow between the acceleration jumps
    when jerk impulses make the path infeasible (else None); ``notes`` say how jerk was treated; ``ik`` and
    ``orientation`` the IK solver and tool task mode the motion was solved with.
    """

    arm: str
    base: pin.SE3
    v_max: float
    cycle_time: float
    binding: Binding
    utilisation: Mapping[str, Mapping[str, float | None]]
    feasible: bool
    sampled_v_max: float
    accuracy: float
    samples: int
    limits: JointLimits
    v_max_ignoring_impulses: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    max_condition: float = math.nan
    ik: str = "analytic"
    orientation: str = "free"

    def record(self) -> dict[str, Any]:
        """The ``loopkin fit --json`` document (SI units); other tools read ``v_max``, ``cycle_time``, ``binding``,
        ``utilisation``, ``arm``, ``base``."""
        return {
            "arm": self.arm,
            "base": base_record(self.base),
            "v_max": self.v_max,
            "cycle_time": json_number(self.cycle_time),
            "feasible": self.feasible,
            "binding": self.binding.record(),
            "utilisation": {
                j: {q: None if r is None else json_number(r) for q, r in u.items()} for j, u in self.utilisation.items()
            },
            "sampled_v_max": json_number(self.sampled_v_max),
            "accuracy": self.accuracy,
            "samples": self.samples,
            "v_max_ignoring_impulses": self.v_max_ignoring_impulses,
            "max_condition": json_number(self.max_condition),
            "limits_sources": dict(self.limits.sources),
            "notes": list(self.notes),
            "ik": self.ik,
            "orientation": self.orientation,
        }


def base_record(base: pin.SE3) -> dict[str, Any]:
    """A base as ``xyz`` [m], ``yaw`` [rad] (when it is a turn about z, else None), the ``option`` for ``--base``
    and the 4×4 ``homogeneous`` world_from_base."""
    rotation, xyz = np.asarray(base.rotation), np.asarray(base.translation)
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    pure = bool(np.allclose(rotation, [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], atol=1e-12))
    option = ",".join(f"{x:.6g}" for x in [*xyz, yaw]) if pure else None
    return {
        "xyz": xyz.tolist(),
        "yaw": yaw if pure else None,
        "option": option,
        "homogeneous": np.asarray(base.homogeneous).tolist(),
    }
