"""Flexible-joint model of Spong (1987), "Modeling and control of elastic joint robots", J. Dyn. Sys. Meas. Control
109(4):310-319, with per-joint drive data.

Link side:   M(q) q̈ + h(q, q̇) = K (θ − q) + D (θ̇ − q̇)
Motor side:  B θ̈ + K (θ − q) + D (θ̇ − q̇) = u

q (nv,) link positions, θ (nv,) motor positions reflected through the transmission (same units as q), K, D, B
diagonal (nv,) [N·m/rad, N·m·s/rad, kg·m² for revolute joints; N/m, N·s/m, kg for prismatic ones], u the motor
torque at the joint side [N·m or N]. As in Spong's model the rotors' gyroscopic coupling is neglected and their mass
belongs to the links (the URDF), so gravity acts on the link side only.

Default drive data (:func:`default_drives`), chosen for arms of this size (effort limits 50-500 N·m / N):

- Revolute joints: a Harmonic Drive cup-type unit at ratio N = 100. Torsional stiffness: the low-torque region K1,
  the softest of the catalogue's three (the loop's torques are small): size 32, K1 = 6.7·10⁴ N·m/rad (Harmonic Drive
  AG, CHA series manual 1018854 12/2015, §4.2 worked example: K1 = 6.7·10⁴, K2 = 1.1·10⁵, K3 = 1.2·10⁵ N·m/rad
  with T1 = 29 N·m, T2 = 108 N·m) for joints with an effort limit ≥ 100 N·m; size 25 for the lighter ones, its K1
  scaled by (25/32)³ (stiffness of a geometrically similar gear grows with size cubed): 3.2·10⁴ N·m/rad.
- Prismatic joints: a ball screw of lead 10 mm, Ø20 mm (root Ø17.5 mm). Axial stiffness in series (THK's catalogue
  formula for the shaft, K_s = A E / L): shaft A = 2.41·10⁻⁴ m², E = 206 GPa, L = 0.5 m (the longest stroke, nut
  farthest from the fixed bearing) → 9.9·10⁷ N/m; preloaded nut 4·10⁸ N/m and support bearing 10⁹ N/m (typical
  catalogue values for this size, assumed) → K = 7.3·10⁷ N/m.
- Reflected motor inertia B = J_m N² (revolute) or J_m (2π / lead)² (prismatic), J_m = 0.5·10⁻⁴ kg·m², the rotor
  of a 400 W AC servomotor (rated ≈ 1.3 N·m, 60 mm frame; catalogues list 0.3-0.6·10⁻⁴ kg·m²): B = 0.5 kg·m²
  per revolute joint, 19.7 kg per prismatic one.
- Damping: D = 2 ζ √(K μ), μ = (1/B + 1/I)⁻¹ with I the joint's diagonal entry of M(q) at the start of the path,
  ζ = 0.05 (lightly damped gear; an assumption, strain-wave gears are reported at a few percent).

All of it is overridable (:class:`DriveParameters` fields, :meth:`DriveParameters.scaled`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.robots import Arm

#: Harmonic Drive size-32 K1 [N·m/rad] (CHA manual §4.2) and the size-25 value scaled by (25/32)³.
K_HD32 = 6.7e4
K_HD25 = K_HD32 * (25.0 / 32.0) ** 3
#: Effort limit [N·m] from which a revolute joint gets the size-32 unit.
HD32_FROM_EFFORT = 100.0
#: Ball-screw axis [N/m]: shaft A·E/L in series with nut and support bearing.
K_SHAFT = 2.41e-4 * 206e9 / 0.5
K_BALLSCREW = 1.0 / (1.0 / K_SHAFT + 1.0 / 4e8 + 1.0 / 1e9)
#: Rotor inertia [kg·m²], harmonic-drive ratio, ball-screw lead [m].
J_MOTOR = 0.5e-4
GEAR_RATIO = 100.0
LEAD = 0.010
#: Damping ratio of the joint mode at the default stiffness.
ZETA_JOINT = 0.05
#: Motor position loop: bandwidth [Hz] and damping ratio (with the motor inertia alone).
BANDWIDTH_HZ = 20.0
ZETA_LOOP = 1.0


@dataclass(frozen=True)
class DriveParameters:
    """Per-joint drive data: ``K`` (nv,) stiffness [N·m/rad or N/m], ``D`` (nv,) damping [N·m·s/rad or N·s/m],
    ``B`` (nv,) reflected motor inertia [kg·m² or kg]; ``sources`` says where each came from. ``K = inf`` marks the
    rigid reference (link and motor one body of inertia M(q) + B)."""

    K: FloatArray
    D: FloatArray
    B: FloatArray
    sources: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        n = self.K.shape[0]
        for name in ("K", "D", "B"):
            value = getattr(self, name)
            if value.shape != (n,):
                raise ValueError(f"DriveParameters.{name} must have shape ({n},), got {value.shape}")
        if not (np.all(self.K > 0) and np.all(self.D >= 0) and np.all(np.isfinite(self.D))):
            raise InvalidInput("drives", f"K={self.K.tolist()}, D={self.D.tolist()}", "K > 0 and finite D >= 0")
        if not (np.all(self.B > 0) and np.all(np.isfinite(self.B))):
            raise InvalidInput("drives", f"B={self.B.tolist()}", "finite motor inertias B > 0")
        if np.any(np.isinf(self.K)) and not np.all(np.isinf(self.K)):
            raise InvalidInput("drives", f"K={self.K.tolist()}", "all joints elastic or all rigid (K = inf)")

    @property
    def rigid(self) -> bool:
        return bool(np.all(np.isinf(self.K)))

    def scaled(self, factor: float) -> DriveParameters:
        """Stiffness × ``factor`` (``inf``: the rigid reference); D and B unchanged (the same gear and motor with a
        stiffer or softer spring, so ζ falls as 1/√factor)."""
        if not (factor > 0):
            raise InvalidInput("stiffness", f"factor {factor!r}", "a stiffness factor > 0 (inf for rigid)")
        return replace(self, K=self.K * factor)

    def frequencies(self, inertia: FloatArray) -> FloatArray:
        """(nv,) joint-mode angular frequencies √(K (1/B + 1/I)) [rad/s] for link inertias ``inertia`` (nv,)."""
        return np.asarray(np.sqrt(self.K * (1.0 / self.B + 1.0 / inertia)), dtype=float)


def link_inertias(arm: Arm, q: FloatArray) -> FloatArray:
    """(nv,) diagonal of the joint-space inertia M(q) [kg·m² or kg] (CRBA)."""
    data = arm.model.createData()
    return np.array(np.diag(pin.crba(arm.model, data, q)), dtype=float)


def default_drives(arm: Arm, q0: FloatArray) -> DriveParameters:
    """The default drive data of ``arm`` (module docstring), damping tuned at configuration ``q0`` (nq,)."""
    effort = arm.limits.effort
    K, B, sources = [], [], []
    for j, revolute in enumerate(arm.spec.revolute):
        if revolute:
            big = effort[j] >= HD32_FROM_EFFORT
            K.append(K_HD32 if big else K_HD25)
            B.append(J_MOTOR * GEAR_RATIO**2)
            sources.append(f"Harmonic Drive size {32 if big else 25} K1, ratio {GEAR_RATIO:g}")
        else:
            K.append(K_BALLSCREW)
            B.append(J_MOTOR * (2.0 * math.pi / LEAD) ** 2)
            sources.append(f"ball screw Ø20 lead {LEAD * 1e3:g} mm")
    k, b = np.array(K), np.array(B)
    mu = 1.0 / (1.0 / b + 1.0 / link_inertias(arm, q0))
    d = 2.0 * ZETA_JOINT * np.sqrt(k * mu)
    return DriveParameters(K=k, D=d, B=b, sources=tuple(sources))


@dataclass(frozen=True)
class MotorPD:
    """PD on the motor position: u = u_ff + kp (θ_d − θ) + kd (θ̇_d − θ̇), ``kp``, ``kd`` (nv,).

    Built by :meth:`bandwidth` as kp = B ω_c², kd = 2 ζ_c B ω_c: the loop around the motor inertia alone has
    natural frequency ω_c = 2π f_c and damping ratio ζ_c. ``off()`` is feedforward alone."""

    kp: FloatArray
    kd: FloatArray
    f_c: float = 0.0

    @classmethod
    def bandwidth(cls, B: FloatArray, f_c: float = BANDWIDTH_HZ, zeta: float = ZETA_LOOP) -> MotorPD:
        omega = 2.0 * math.pi * f_c
        return cls(kp=B * omega**2, kd=2.0 * zeta * B * omega, f_c=f_c)

    @classmethod
    def off(cls, nv: int) -> MotorPD:
        return cls(kp=np.zeros(nv), kd=np.zeros(nv), f_c=0.0)
