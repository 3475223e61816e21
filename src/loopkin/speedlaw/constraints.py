"""The limits of a joint path as linear constraints in (u, x) = (s̈, ṡ²): lo ≤ A(s) u + B(s) x + C(s) ≤ hi.

With q̇ = q′ ṡ, q̈ = q′ s̈ + q″ ṡ² and τ = a s̈ + b ṡ² + c (:mod:`loopkin.speedlaw.joint_path`), every second-order
limit is linear in (u, x) at each s:

- joint velocity |q̇_j| ≤ v_j:      A = 0,    B = q′_j²,  C = 0,    x B ≤ v_j²  (one-sided);
- joint acceleration |q̈_j| ≤ α_j:  A = q′_j, B = q″_j,  C = 0,    −α_j ≤ … ≤ α_j;
- joint effort |τ_j| ≤ τ_j:         A = a_j,  B = b_j,   C = c_j,  −τ_j ≤ … ≤ τ_j;
- tool speed |ṗ| = ṡ ≤ V (|p′| = 1): A = 0,    B = 1,     C = 0,    x ≤ V².

A limit that is ``inf`` gives no row. Jerk (third order) is not of this form: see :mod:`loopkin.speedlaw.jerk`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopkin.inputs import FloatArray, require_shape
from loopkin.limits import JointLimits
from loopkin.speedlaw.joint_path import JointPathSamples


@dataclass(frozen=True)
class Kinds:
    """The R kinds of row: ``joint`` (R,) the joint's name (or ``tool``), ``quantity`` (R,) the limit's name,
    ``lo``/``hi`` (R,) bounds of A u + B x + C (in the quantity's unit, squared for speeds), ``limit`` (R,) the
    limit as the table states it (m/s, rad/s, rad/s², N·m…)."""

    joint: tuple[str, ...]
    quantity: tuple[str, ...]
    lo: FloatArray
    hi: FloatArray
    limit: FloatArray

    def __len__(self) -> int:
        return len(self.joint)

    def label(self, r: int) -> str:
        """``joint quantity limit`` of row kind ``r``, for messages."""
        units = {"velocity": "rad/s or m/s", "acceleration": "rad/s² or m/s²", "effort": "N·m or N",
                 "tool speed": "m/s"}  # fmt: skip
        return f"{self.joint[r]} {self.quantity[r]} limit {self.limit[r]:.6g} [{units[self.quantity[r]]}]"


@dataclass(frozen=True)
class Rows:
    """Coefficients at N samples for the R kinds: ``A``, ``B``, ``C`` (N, R)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray

    def __post_init__(self) -> None:
        require_shape("Rows.A", self.A, (None, None))
        for name in ("B", "C"):
            require_shape(f"Rows.{name}", getattr(self, name), self.A.shape)

    def values(self, u: FloatArray, x: FloatArray) -> FloatArray:
        """(N, R) A u + B x + C at per-sample s̈ ``u`` (N,) [m/s²] and ṡ² ``x`` (N,) [m²/s²]."""
        return np.asarray(self.A * u[:, None] + self.B * x[:, None] + self.C)


def kinds(limits: JointLimits, tool_speed_max: float | None) -> Kinds:
    """The row kinds of ``limits`` (finite bounds only) and the optional tool speed bound [m/s]."""
    joint: list[str] = []
    quantity: list[str] = []
    lo: list[float] = []
    hi: list[float] = []
    limit: list[float] = []
    for name, values in (("velocity", limits.velocity), ("acceleration", limits.acceleration),
                         ("effort", limits.effort)):  # fmt: skip
        for j, value in enumerate(values):
            if not np.isfinite(value):
                continue
            joint.append(limits.names[j])
            quantity.append(name)
            limit.append(float(value))
            lo.append(-np.inf if name == "velocity" else -float(value))
            hi.append(float(value) ** 2 if name == "velocity" else float(value))
    if tool_speed_max is not None:
        joint.append("tool")
        quantity.append("tool speed")
        limit.append(tool_speed_max)
        lo.append(-np.inf)
        hi.append(tool_speed_max**2)
    return Kinds(joint=tuple(joint), quantity=tuple(quantity), lo=np.array(lo), hi=np.array(hi), limit=np.array(limit))


def rows(samples: JointPathSamples, limits: JointLimits, kind: Kinds) -> Rows:
    """The (N, R) coefficients of ``kind`` at the joint path ``samples``."""
    n = len(samples)
    index = {name: j for j, name in enumerate(limits.names)}
    A, B, C = np.zeros((n, len(kind))), np.zeros((n, len(kind))), np.zeros((n, len(kind)))
    for r, (joint, quantity) in enumerate(zip(kind.joint, kind.quantity, strict=True)):
        if quantity == "tool speed":
            B[:, r] = 1.0
            continue
        j = index[joint]
        if quantity == "velocity":
            B[:, r] = samples.dq[:, j] ** 2
        elif quantity == "acceleration":
            A[:, r], B[:, r] = samples.dq[:, j], samples.ddq[:, j]
        else:
            A[:, r], B[:, r], C[:, r] = samples.a[:, j], samples.b[:, j], samples.c[:, j]
    return Rows(A=A, B=B, C=C)
