"""Cross-checks of a solved arm trajectory, each against something independent of the step it checks.

Every check returns a :class:`Check` with the largest error found, the tolerance it is held to and the unit. The
tolerances are stated beside each check and in the README.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.dynamics import energies, rnea_torques
from loopkin.inputs import FloatArray

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Tolerances of the checks [unit of each check]. FK is exact up to rounding of O(1 m) coordinates.
TOL_FK = 1e-12  # [m]
TOL_NUMERICAL_IK = 1e-9  # [rad or m]
TOL_VELOCITY = 1e-10  # [m/s]
TOL_ACCELERATION = 1e-8  # [m/s²]
TOL_GRAVITY = 1e-9  # relative to max |g(q)|
TOL_CRBA = 1e-9  # relative to max |τ|


@dataclass(frozen=True)
class Check:
    """One named check: ``max_error`` against ``tolerance`` (both in ``unit``)."""

    name: str
    description: str
    max_error: float
    tolerance: float
    unit: str

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.max_error) and self.max_error <= self.tolerance)

    def record(self) -> dict[str, object]:
        return {
            "name": self.name,
            "description": self.description,
            "max_error": self.max_error,
            "tolerance": self.tolerance,
            "unit": self.unit,
            "passed": self.passed,
        }


def tool_positions(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray) -> FloatArray:
    """``(N, 3)`` tool frame positions [m] in the base frame by Pinocchio's forward kinematics."""
    out = np.empty((q.shape[0], 3))
    for i, qi in enumerate(q):
        pin.forwardKinematics(model, data, qi)
        out[i] = pin.updateFramePlacement(model, data, frame_id).translation
    return out


def check_fk(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    q: FloatArray,
    target: FloatArray,
    tolerance: float = TOL_FK,
    solver: str = "analytic",
) -> Check:
    """FK(q) against the planned positions (N, 3) [m], both in the base frame. ``tolerance``: :data:`TOL_FK` for a
    closed form; a numerical IK is held to its own stopping tolerance."""
    error = np.linalg.norm(tool_positions(model, data, frame_id, q) - target, axis=1).max()
    return Check("fk_position", f"Pinocchio FK of the {solver} IK vs planned position", float(error), tolerance, "m")


def check_tool_motion(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[Check, Check]:
    """Pinocchio's forward kinematics with (q, q̇, q̈) gives back the planned tool velocity and classical
    acceleration (N, 3) in the base frame: an independent path from the Jacobian solves that produced q̇, q̈."""
    v_err = a_err = 0.0
    for i in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[i], qd[i], qdd[i])
        v_err = max(
            v_err, float(np.linalg.norm(pin.getFrameVelocity(model, data, frame_id, _LWA).linear - velocity[i]))
        )
        a = pin.getFrameClassicalAcceleration(model, data, frame_id, _LWA).linear
        a_err = max(a_err, float(np.linalg.norm(a - acceleration[i])))
    return (
        Check("fk_velocity", "frame velocity at (q, q̇) vs planned velocity", v_err, TOL_VELOCITY, "m/s"),
        Check("fk_acceleration", "classical acceleration at (q, q̇, q̈) vs planned", a_err, TOL_ACCELERATION, "m/s²"),
    )


def _smooth_stencils(t: FloatArray, jumps: FloatArray, reach: int) -> FloatArray:
    """Indices i whose stencil i-reach … i+reach lies inside [0, N) and does not straddle a jump time."""
    n = t.shape[0]
    idx = np.arange(reach, n - reach)
    ok = np.ones(idx.shape, dtype=bool)
    for jump in jumps:
        ok &= ~((t[idx - reach] < jump) & (t[idx + reach] > jump))
        ok &= ~np.isclose(t[idx], jump, rtol=0, atol=1e-12)  # a sample on the jump takes one side's value
    return idx[ok]


def check_finite_differences(
    name: str, t: FloatArray, f: FloatArray, df: FloatArray, jumps: FloatArray, unit: str
) -> Check:
    """Central differences of ``f`` (N, k) on the uniform grid ``t`` against ``df`` (N, k), away from ``jumps``.

    The error of a central difference with step h is at most h²/6 · max|f'''|. f''' is estimated from the second
    difference of ``df``; the tolerance is h² · that estimate (6 times the bound, room for the estimate's own
    error) plus rounding, 1e-9 · max|f| / h. It is a check of order: a q̇ off by more than O(h²) fails.
    """
    h = float(np.median(np.diff(t)))
    i = _smooth_stencils(t, jumps, 1)
    i = i[np.isclose(t[i + 1] - t[i], h, rtol=1e-6) & np.isclose(t[i] - t[i - 1], h, rtol=1e-6)]
    if i.size == 0:
        return Check(name, f"finite differences ({unit})", float("nan"), 0.0, unit)
    fd = (f[i + 1] - f[i - 1]) / (2 * h)
    error = float(np.abs(fd - df[i]).max())
    third = np.abs(df[i + 1] - 2 * df[i] + df[i - 1]).max() / h**2
    tolerance = float(h**2 * third + 1e-9 * np.abs(f).max() / h)
    return Check(name, f"central differences (h = {h:g} s) vs analytic derivative", error, tolerance, unit)


def check_gravity(model: pin.Model, data: pin.Data, q: FloatArray) -> Check:
    """loopkin's torque stage (:func:`~loopkin.dynamics.rnea_torques`, the call that produced τ, with its thread
    pool and model copies) at q̇ = q̈ = 0 against Pinocchio's ``computeGeneralizedGravity`` on ``model``: catches a
    torque stage that runs on a stale or wrong model (gravity, base, masses) or mixes up its samples."""
    zero = np.zeros((q.shape[0], model.nv))
    static = rnea_torques(model, data, q, zero, zero)
    error = scale = 0.0
    for qi, tau in zip(q, static, strict=True):
        g = pin.computeGeneralizedGravity(model, data, qi)
        error = max(error, float(np.abs(tau - g).max()))
        scale = max(scale, float(np.abs(g).max()))
    description = "torque stage at (q, 0, 0) vs generalized gravity"
    return Check("rnea_gravity", description, error, TOL_GRAVITY * max(scale, 1.0), "N·m|N")


def check_crba(
    model: pin.Model, data: pin.Data, q: FloatArray, qd: FloatArray, qdd: FloatArray, tau: FloatArray
) -> Check:
    """τ = M(q) q̈ + h(q, q̇) with M from CRBA and h from the nonlinear effects."""
    error = 0.0
    for i in range(q.shape[0]):
        mass = pin.crba(model, data, q[i])
        mass = np.triu(mass) + np.triu(mass, 1).T  # CRBA fills the upper triangle
        h = pin.nonLinearEffects(model, data, q[i], qd[i])
        error = max(error, float(np.abs(mass @ qdd[i] + h - tau[i]).max()))
    scale = max(float(np.abs(tau).max()), 1.0)
    return Check("rnea_crba", "RNEA vs M(q) q̈ + h(q, q̇) (CRBA)", error, TOL_CRBA * scale, "N·m|N")


def check_power(
    t: FloatArray, tau: FloatArray, qd: FloatArray, kinetic: FloatArray, potential: FloatArray, jumps: FloatArray
) -> Check:
    """Power balance τ·q̇ = d/dt (kinetic + potential energy), by central differences of the energy.

    The power jumps with q̈ where the path's acceleration jumps (T1 and T2 of a loop), so stencils across those
    times are left out; tolerance as in
    :func:`check_finite_differences` (O(h²) with the third derivative estimated from the power itself).
    """
    power = np.einsum("ij,ij->i", tau, qd)
    energy = (kinetic + potential)[:, None]
    check = check_finite_differences("power_balance", t, energy, power[:, None], jumps, "W")
    return Check("power_balance", "τ·q̇ vs d/dt (kinetic + potential energy)", check.max_error, check.tolerance, "W")


TOL_ORIENTATION = 1e-9  # [rad], the numerical IK's stopping tolerance
TOL_ANGULAR_VELOCITY = 1e-10  # [rad/s]
TOL_ANGULAR_ACCELERATION = 1e-8  # [rad/s²]


def check_orientation(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray, task: Any) -> Check:
    """The tool orientation of FK(q) against the task's target: the rotation angle for ``fixed``, the angle between
    the z axes for ``axis`` [rad]."""
    error = 0.0
    for qi in q:
        pin.forwardKinematics(model, data, qi)
        error = max(error, task.orientation_error(pin.updateFramePlacement(model, data, frame_id).rotation))
    what = "rotation" if task.mode == "fixed" else "z axis"
    return Check("fk_orientation", f"Pinocchio FK tool {what} vs target", error, TOL_ORIENTATION, "rad")


def check_tool_angular(
    model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray, qd: FloatArray, qdd: FloatArray, task: Any
) -> tuple[Check, Check]:
    """Pinocchio's forward kinematics with (q, q̇, q̈): the held orientation rows of the tool's angular velocity
    and acceleration (all of ω for ``fixed``, ω ⊥ z for ``axis``) are zero."""
    rows = task.selector[3:, 3:]
    w_err = a_err = 0.0
    for i in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[i], qd[i], qdd[i])
        w_err = max(w_err, float(np.abs(rows @ pin.getFrameVelocity(model, data, frame_id, _LWA).angular).max()))
        alpha = pin.getFrameClassicalAcceleration(model, data, frame_id, _LWA).angular
        a_err = max(a_err, float(np.abs(rows @ alpha).max()))
    return (
        Check(
            "fk_angular_velocity",
            "held rows of the tool's angular velocity at (q, q̇)",
            w_err,
            TOL_ANGULAR_VELOCITY,
            "rad/s",
        ),
        Check(
            "fk_angular_acceleration",
            "held rows of the tool's angular acceleration at (q, q̇, q̈)",
            a_err,
            TOL_ANGULAR_ACCELERATION,
            "rad/s²",
        ),
    )


def motion_checks(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    q: FloatArray,
    t: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    tau: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
    coordinates: FloatArray,
    jumps: FloatArray,
) -> tuple[Check, ...]:
    """The checks every solution gets after those of its IK: the tool's velocity and acceleration (base frame,
    ``velocity``, ``acceleration`` (N, 3) [m/s, m/s²]) by the Jacobian, q̇ and q̈ against finite differences of
    ``coordinates`` (N, nv) [rad or m] and of q̇ (not across the path's acceleration ``jumps`` (K,) [s], where q̈
    jumps too), gravity, the CRBA and the power balance."""
    kinetic, potential = energies(model, data, q, qd)
    return (
        *check_tool_motion(model, data, frame_id, q, qd, qdd, velocity, acceleration),
        check_finite_differences("fd_qd", t, coordinates, qd, jumps, "rad/s|m/s"),
        check_finite_differences("fd_qdd", t, qd, qdd, jumps, "rad/s²|m/s²"),
        check_gravity(model, data, q),
        check_crba(model, data, q, qd, qdd, tau),
        check_power(t, tau, qd, kinetic, potential, jumps),
    )


def wrapped_distance(model: pin.Model, a: FloatArray, b: FloatArray) -> FloatArray:
    """(N,) largest |a ⊖ b| per row [rad or m] (``pin.difference``: angles compared on the circle)."""
    return np.array([np.abs(pin.difference(model, bi, ai)).max() for ai, bi in zip(a, b, strict=True)])
