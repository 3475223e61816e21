"""The limits of a joint path as linear constraints in (u, x) = (s̈, ṡ²): lo ≤ A(s) u + B(s) x + C(s) ≤ hi.

With q̇ = q′ ṡ, q̈ = q′ s̈ + q″ ṡ² and τ = a s̈ + b ṡ² + c (:mod:`loopkin.speedlaw.joint_path`), every second-order
limit is linear in (u, x) at each s:

- joint velocity |q̇_j| ≤ v_j:      A = 0,    B = q′_j²,  C = 0,    x B ≤ v_j²  (one-sided);
- joint acceleration |q̈_j| ≤ α_j:  A = q′_j, B = q″_j,  C = 0,    −α_j ≤ … ≤ α_j;
- joint effort |τ_j| ≤ τ_j:         A = a_j,  B = b_j,   C = c_j,  −τ_j ≤ … ≤ τ_j;
- tool speed |ṗ| = ṡ ≤ V (|p′| = 1): A = 0,    B = 1,     C = 0,    x ≤ V²;
- tool acceleration |p̈| ≤ a_max: p̈ = p′ s̈ + p″ ṡ² is linear in (u, x), so |p̈| ≤ a_max is a disc (a second-order
  cone), not a row. In the orthonormal frame e₁ = p′/|p′|, e₂ ⊥ e₁ in the plane of p′ and p″, p̈ has components
  c₁ = |p′| u + (p″·e₁) x and c₂ = |p″ − (p″·e₁) e₁| x; the disc is replaced by the regular 2n-gon inscribed in it
  (n = :data:`TOOL_ACC_SIDES` two-sided rows, normals at θ_k = (k + ½) π/n): A = |p′| cos θ_k,
  B = (p″·e₁) cos θ_k + |p″⊥| sin θ_k, C = 0, |…| ≤ a_max cos(π/2n). Conservative: where every row holds,
  |p̈| ≤ a_max. Exact where p̈ is along a vertex of the polygon, at θ = 0, π/2, π (n even): the straight legs
  (p″ = 0, pure tangential), and pure centripetal acceleration; elsewhere it loses at most 1 − cos(π/2n) of a_max
  (0.48 % at n = 16).

A limit that is ``inf`` gives no row. Jerk (third order) is not of this form: see :mod:`loopkin.speedlaw.jerk`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from loopkin.inputs import FloatArray, require_shape
from loopkin.limits import JointLimits
from loopkin.speedlaw.joint_path import JointPathSamples

#: Two-sided rows of the tool-acceleration polygon (a regular 2n-gon inscribed in the disc |p̈| ≤ a_max).
TOOL_ACC_SIDES = 16


@dataclass(frozen=True)
class Kinds:
    """The R kinds of row: ``joint`` (R,) the joint's name (or ``tool``), ``quantity`` (R,) the limit's name,
    ``lo``/``hi`` (R,) bounds of A u + B x + C (in the quantity's unit, squared for speeds), ``limit`` (R,) the
    limit as the table states it (m/s, rad/s, rad/s², N·m…); ``angle`` (R,) the normal θ [rad] of a
    tool-acceleration row (NaN for the others; empty: no such rows)."""

    joint: tuple[str, ...]
    quantity: tuple[str, ...]
    lo: FloatArray
    hi: FloatArray
    limit: FloatArray
    angle: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.joint)

    def label(self, r: int) -> str:
        """``joint quantity limit`` of row kind ``r``, for messages."""
        units = {
            "velocity": "rad/s or m/s",
            "acceleration": "rad/s² or m/s²",
            "effort": "N·m or N",
            "tool speed": "m/s",
            "tool acceleration": "m/s²",
        }
        what = self.quantity[r] if self.joint[r] == "tool" else f"{self.joint[r]} {self.quantity[r]}"  # not "tool tool"
        return f"{what} limit {self.limit[r]:.6g} [{units[self.quantity[r]]}]"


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


def kinds(
    limits: JointLimits, tool_speed_max: float | None, tool_acc_max: float | None = None, sides: int = TOOL_ACC_SIDES
) -> Kinds:
    """The row kinds of ``limits`` (finite bounds only), the optional tool speed bound [m/s] and the optional tool
    acceleration bound [m/s²] (``sides`` two-sided rows of its polygon, module docstring)."""
    joint: list[str] = []
    quantity: list[str] = []
    lo: list[float] = []
    hi: list[float] = []
    limit: list[float] = []
    for name, values in (
        ("velocity", limits.velocity),
        ("acceleration", limits.acceleration),
        ("effort", limits.effort),
    ):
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
    angle = [np.nan] * len(joint)
    if tool_acc_max is not None:
        inner = tool_acc_max * np.cos(np.pi / (2 * sides))
        for k in range(sides):
            joint.append("tool")
            quantity.append("tool acceleration")
            limit.append(tool_acc_max)
            lo.append(-inner)
            hi.append(inner)
            angle.append((k + 0.5) * np.pi / sides)
    return Kinds(
        joint=tuple(joint),
        quantity=tuple(quantity),
        lo=np.array(lo),
        hi=np.array(hi),
        limit=np.array(limit),
        angle=np.array(angle) if tool_acc_max is not None else np.zeros(0),
    )


def rows(samples: JointPathSamples, limits: JointLimits, kind: Kinds) -> Rows:
    """The (N, R) coefficients of ``kind`` at the joint path ``samples``."""
    n = len(samples)
    index = {name: j for j, name in enumerate(limits.names)}
    A, B, C = np.zeros((n, len(kind))), np.zeros((n, len(kind))), np.zeros((n, len(kind)))
    if kind.angle.size:
        # p̈ = c₁ e₁ + c₂ e₂ with c₁ = |p′| u + (p″·e₁) x, c₂ = |p″⊥| x (module docstring).
        speed = np.linalg.norm(samples.tangent, axis=1)
        e1 = samples.tangent / speed[:, None]
        along = np.einsum("ni,ni->n", samples.curvature, e1)
        across = np.linalg.norm(samples.curvature - along[:, None] * e1, axis=1)
    for r, (joint, quantity) in enumerate(zip(kind.joint, kind.quantity, strict=True)):
        if quantity == "tool speed":
            B[:, r] = 1.0
            continue
        if quantity == "tool acceleration":
            cos, sin = np.cos(kind.angle[r]), np.sin(kind.angle[r])
            A[:, r], B[:, r] = speed * cos, along * cos + across * sin
            continue
        j = index[joint]
        if quantity == "velocity":
            B[:, r] = samples.dq[:, j] ** 2
        elif quantity == "acceleration":
            A[:, r], B[:, r] = samples.dq[:, j], samples.ddq[:, j]
        else:
            A[:, r], B[:, r], C[:, r] = samples.a[:, j], samples.b[:, j], samples.c[:, j]
    return Rows(A=A, B=B, C=C)
