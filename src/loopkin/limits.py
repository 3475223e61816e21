"""Joint limits as one object that every consumer reads: the limit check of ``solve``, the fastest feasible speed,
the figures' limit lines and the service.

A :class:`JointLimits` holds, per joint (in the model's velocity order, ``nv`` entries), the position range and the
symmetric bounds on velocity, acceleration, jerk and effort. A bound that is not known is ``inf`` (never checked).
Position limits are per configuration coordinate of one-DoF joints; for joints whose ``nq`` differs from ``nv``
(continuous joints stored as cos/sin) the position range is ``-inf … inf``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from loopkin.inputs import FloatArray, require_shape

#: The quantities a joint can be limited in, in the order the limit check looks at them.
QUANTITIES = ("position", "velocity", "acceleration", "jerk", "effort")


@dataclass(frozen=True)
class Violation:
    """The first sample where a joint leaves its limits: ``sample`` index, time ``t`` [s], ``value`` and ``limit``
    (the bound it crossed, signed)."""

    joint: str
    quantity: str
    sample: int
    t: float
    value: float
    limit: float


@dataclass(frozen=True)
class JointLimits:
    """Limits of ``names`` (nv joints): ``lower``/``upper`` positions (nv,) [rad or m]; ``velocity`` (nv,)
    [rad/s or m/s], ``acceleration`` [rad/s² or m/s²], ``jerk`` [rad/s³ or m/s³], ``effort`` [N·m or N], each a
    symmetric bound ±value (``inf`` where unknown). ``sources`` says where each quantity came from."""

    names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    effort: FloatArray
    sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.names)
        for name in ("lower", "upper", *QUANTITIES[1:]):
            require_shape(f"JointLimits.{name}", getattr(self, name), (n,))

    @classmethod
    def from_model(cls, model: pin.Model, names: tuple[str, ...] | None = None) -> JointLimits:
        """Position, velocity and effort limits as the URDF gives them (Pinocchio's model); acceleration and jerk
        unknown (``inf``)."""
        nv = model.nv
        lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
        joint_names = []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            joint_names.append(model.names[j])
            if joint.nq == joint.nv == 1:
                lower[joint.idx_v] = model.lowerPositionLimit[joint.idx_q]
                upper[joint.idx_v] = model.upperPositionLimit[joint.idx_q]
        unknown = np.full(nv, np.inf)
        return cls(
            names=tuple(joint_names) if names is None else tuple(names),
            lower=lower,
            upper=upper,
            velocity=np.array(model.velocityLimit, dtype=float),
            acceleration=unknown.copy(),
            jerk=unknown.copy(),
            effort=np.array(model.effortLimit, dtype=float),
            sources={"position": "URDF", "velocity": "URDF", "effort": "URDF"},
        )

    def bounds(self, quantity: str) -> tuple[FloatArray, FloatArray]:
        """(nv,) lower and upper bound of ``quantity`` (one of :data:`QUANTITIES`)."""
        if quantity == "position":
            return self.lower, self.upper
        bound: FloatArray = getattr(self, quantity)
        return -bound, bound

    def first_violation(self, t: FloatArray, values: Mapping[str, FloatArray]) -> Violation | None:
        """The first violation over ``values`` (quantity → (N, nv) per sample), quantities in :data:`QUANTITIES`
        order, or None when every sample is within every limit."""
        for quantity in QUANTITIES:
            if quantity not in values:
                continue
            x = values[quantity]
            low, high = self.bounds(quantity)
            bad = (x < low) | (x > high)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                value = float(x[i, j])
                limit = float(low[j] if value < low[j] else high[j])
                return Violation(self.names[j], quantity, int(i), float(t[i]), value, limit)
        return None

    def items(self) -> Iterator[tuple[str, FloatArray, FloatArray]]:
        """(quantity, lower, upper) for every quantity."""
        for quantity in QUANTITIES:
            yield (quantity, *self.bounds(quantity))
