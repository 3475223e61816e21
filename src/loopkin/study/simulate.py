"""Feedforward + motor PD on the flexible-joint arm (:mod:`loopkin.study.model`), integrated by fixed-step RK4.

Reference (:func:`build_reference`): the planned tool motion mapped to q_d, q̇_d, q̈_d by loopkin's pipeline
(analytic IK, Jacobian, drift) and τ_d = RNEA(q_d, q̇_d, q̈_d). For the link to follow q_d the joint must carry
τ_d: K e + D ė = τ_d with e = θ_d − q_d, so the motor leads by θ_d = q_d + e. Without damping e = K⁻¹ τ_d; with
it we take the first-order correction (c = D K⁻¹, a time constant, 0.1-0.3 ms at the defaults):

    e = K⁻¹ (τ_d − c τ̇_d),   ė = K⁻¹ (τ̇_d − c τ̈_d),   ë = K⁻¹ (τ̈_d − c τ⃛_d),

which leaves the link a residual K e + D ė − τ_d = −c² τ̈_d (instead of c τ̇_d for e = K⁻¹ τ_d alone; both fall as
1/K at fixed D). The motor feedforward is what the motor equation needs on (q_d, θ_d):

    u_ff = B (q̈_d + ë) + K e + D ė.

The rigid reference (K = ∞) has one body per joint of inertia M(q) + B: u_ff = τ_d + B q̈_d, PD on the link
(= motor) position.

τ̇_d, τ̈_d, τ⃛_d: second-order finite differences (``np.gradient``, one-sided second order at the ends), applied in
turn, of τ_d on the half-step grid, separately on each interval between the plan's acceleration jumps, so that no
stencil straddles a jump. The loop's acceleration jumps at T1 and T2 (the centripetal acceleration v²/R switches
on and off), so τ_d jumps there by Δτ and θ_d by K⁻¹ Δτ: a step in the motor reference whose derivatives (an
impulse in θ̇_d, a doublet in θ̈_d) no motor can follow. Those impulses are left out, the step is kept: the PD and
the spring see it, and the transient that follows is the part of the tracking error that no feedforward removes.

Integration: classical RK4 at a fixed step h ≤ ``h_max`` (default 0.1 ms), each jump-free interval split into an
integer number of equal steps (so steps start and end on the jumps and every stage sees one side of them; the
stages at a jump take its right-hand limit by sampling the plan at the next float after it), and h ≤
``STABILITY / ω_max`` with ω_max the fastest joint mode √(K (1/B + 1/I)) (plus the PD's own rate kd/B), so RK4
resolves the elastic oscillation. The error is O(h⁴) per unit time; tests show it (halving h).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.paths.plan import Plan
from loopkin.pipeline import solve_arm
from loopkin.robots import Arm
from loopkin.study.model import DriveParameters, MotorPD, link_inertias

#: Default largest RK4 step [s] (0.1 ms).
H_MAX = 1e-4
#: h ω_max bound: RK4's stability limit on an undamped oscillator is 2√2 ≈ 2.83; at 0.3 its amplitude error per
#: period is ~1e-5 and its phase error ~1e-4 rad.
STABILITY = 0.3

Dynamics = Literal["aba", "crba"]


def acceleration_jumps(plan: Plan) -> FloatArray:
    """Times [s] inside (0, t_e) where the plan's acceleration jumps (the loop's T1 and T2)."""
    duration = plan.duration
    return np.array(sorted(float(t) for t in np.atleast_1d(plan.acceleration_jumps) if 0.0 < t < duration), dtype=float)


@dataclass(frozen=True)
class Grid:
    """Times of the RK4 steps: interval ``k`` runs from ``edges[k]`` to ``edges[k+1]`` in ``steps[k]`` steps of
    ``h[k]`` [s]. ``t`` (N,) holds every stage time (the half-step grid of each interval, its two ends included, so
    a jump time appears twice: left then right limit); ``start[k]`` is the index in ``t`` of interval k's first
    point."""

    edges: FloatArray
    steps: tuple[int, ...]
    h: FloatArray
    t: FloatArray
    start: tuple[int, ...]

    @property
    def h_max(self) -> float:
        return float(self.h.max())


def make_grid(duration: float, jumps: FloatArray, h_max: float) -> Grid:
    edges = np.concatenate([[0.0], jumps, [duration]])
    steps, hs, parts, starts = [], [], [], []
    offset = 0
    for a, b in itertools.pairwise(edges):
        n = max(1, math.ceil((b - a) / h_max - 1e-9))
        h = (b - a) / n
        t = a + np.arange(2 * n + 1) * (h / 2.0)
        t[-1] = b
        if a > 0.0:
            t[0] = np.nextafter(a, math.inf)  # right-hand limit at the jump
        steps.append(n)
        hs.append(h)
        parts.append(t)
        starts.append(offset)
        offset += t.size
    return Grid(edges=edges, steps=tuple(steps), h=np.array(hs), t=np.concatenate(parts), start=tuple(starts))


@dataclass(frozen=True)
class Reference:
    """The planned motion on the stage grid: ``q_d``, ``qd_d``, ``qdd_d``, ``tau_d`` and its first three time
    derivatives ``taud_d``, ``taudd_d``, ``tauddd_d`` (N, nv); ``position`` (N, 3) planned tool position [m]
    (world frame)."""

    grid: Grid
    q_d: FloatArray
    qd_d: FloatArray
    qdd_d: FloatArray
    tau_d: FloatArray
    taud_d: FloatArray
    taudd_d: FloatArray
    tauddd_d: FloatArray
    position: FloatArray


def _interval_gradient(grid: Grid, x: FloatArray) -> FloatArray:
    out = np.empty_like(x)
    for k, n in enumerate(grid.steps):
        s = slice(grid.start[k], grid.start[k] + 2 * n + 1)
        out[s] = np.gradient(x[s], grid.h[k] / 2.0, axis=0, edge_order=2)
    return out


def build_reference(plan: Plan, arm: Arm, grid: Grid) -> Reference:
    """q_d, q̇_d, q̈_d, τ_d and τ_d's first two derivatives at every stage time of ``grid``."""
    if arm.model.nq != arm.model.nv:
        raise InvalidInput("arm", f"{arm.name} has nq={arm.model.nq} != nv={arm.model.nv}", "joints with nq = nv")
    samples = plan.sample(grid.t)
    # One thread: a sweep runs one simulation per core side by side.
    solution = solve_arm(plan, samples, arm, validate=False, enforce_limits=False, num_threads=1)
    m, tau = solution.motion, solution.tau
    taud = _interval_gradient(grid, tau)
    taudd = _interval_gradient(grid, taud)
    tauddd = _interval_gradient(grid, taudd)
    return Reference(
        grid=grid,
        q_d=m.q,
        qd_d=m.qd,
        qdd_d=m.qdd,
        tau_d=tau,
        taud_d=taud,
        taudd_d=taudd,
        tauddd_d=tauddd,
        position=samples.position,
    )


@dataclass(frozen=True)
class Motion:
    """Simulated motion at the step times: ``t`` (S,) [s]; ``q``, ``qd``, ``theta``, ``thetad``, ``u`` (S, nv)
    (for the rigid reference θ = q); ``step`` (S,) the RK4 step that led to each row (0 for the first). ``u`` is
    the controller's torque at each logged state (at a jump time its right-hand limit)."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    theta: FloatArray
    thetad: FloatArray
    u: FloatArray
    step: FloatArray


def motor_reference(ref: Reference, drives: DriveParameters) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """θ_d, θ̇_d, θ̈_d and u_ff (N, nv) on the stage grid (module docstring)."""
    if drives.rigid:
        u_ff = ref.tau_d + drives.B * ref.qdd_d
        return ref.q_d, ref.qd_d, ref.qdd_d, u_ff
    K, D = drives.K, drives.D
    c = D / K
    e = (ref.tau_d - c * ref.taud_d) / K
    ed = (ref.taud_d - c * ref.taudd_d) / K
    edd = (ref.taudd_d - c * ref.tauddd_d) / K
    thetadd = ref.qdd_d + edd
    u_ff = drives.B * thetadd + K * e + D * ed
    return ref.q_d + e, ref.qd_d + ed, thetadd, u_ff


def link_acceleration(model: pin.Model, data: pin.Data, method: Dynamics) -> Callable[[Any, Any, Any], FloatArray]:
    """q̈ = M(q)⁻¹ (τ − h(q, q̇)) by ABA, or by CRBA + nonlinear effects and a linear solve."""
    if method == "aba":
        return lambda q, v, tau: pin.aba(model, data, q, v, tau)
    if method != "crba":
        raise InvalidInput("dynamics", repr(method), "'aba' or 'crba'")

    def crba(q: Any, v: Any, tau: Any) -> FloatArray:
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # Pinocchio fills the upper triangle
        return np.asarray(np.linalg.solve(mass, tau - pin.nonLinearEffects(model, data, q, v)), dtype=float)

    return crba


def stable_step(arm: Arm, drives: DriveParameters, pd: MotorPD, q0: FloatArray, h_max: float) -> float:
    """The largest step ≤ ``h_max`` with h ω_max ≤ :data:`STABILITY` (module docstring)."""
    inertia = link_inertias(arm, q0)
    rates = [np.max(pd.kd / drives.B), np.max(np.sqrt(pd.kp / drives.B))]
    if not drives.rigid:
        rates.append(float(np.max(drives.frequencies(inertia))))
        rates.append(float(np.max(drives.D * (1.0 / drives.B + 1.0 / inertia))))
    omega = max(rates)
    return h_max if omega <= 0 else min(h_max, STABILITY / omega)


def simulate(
    ref: Reference,
    model: pin.Model,
    drives: DriveParameters,
    pd: MotorPD,
    *,
    dynamics: Dynamics = "aba",
    x0: FloatArray | None = None,
    forcing: bool = True,
) -> Motion:
    """Integrate the closed loop over ``ref.grid`` by RK4, starting on the reference (or at ``x0`` = (q, q̇, θ, θ̇)
    stacked, (4 nv,)). ``model``: the link side (an arm's ``.model``). ``forcing=False``: u = 0 (free motion)."""
    model = model if not drives.rigid else _with_armature(model, drives.B)
    data = model.createData()
    accel = link_acceleration(model, data, dynamics)
    nv = model.nv
    theta_d, thetad_d, _, u_ff = motor_reference(ref, drives)
    if not forcing:
        u_ff = np.zeros_like(u_ff)
    kp, kd = (pd.kp, pd.kd) if forcing else (np.zeros(nv), np.zeros(nv))
    K, D, B = drives.K, drives.D, drives.B
    rigid = drives.rigid

    def f(i: int, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """State derivative at stage index ``i`` and the motor torque u there."""
        q, v, th, thd = x[:nv], x[nv : 2 * nv], x[2 * nv : 3 * nv], x[3 * nv :]
        if rigid:
            u = u_ff[i] + kp * (theta_d[i] - q) + kd * (thetad_d[i] - v)
            return np.concatenate([v, accel(q, v, u), v, accel(q, v, u)]), u
        u = u_ff[i] + kp * (theta_d[i] - th) + kd * (thetad_d[i] - thd)
        spring = K * (th - q) + D * (thd - v)
        return np.concatenate([v, accel(q, v, spring), thd, (u - spring) / B]), u

    grid = ref.grid
    total = sum(grid.steps) + 1
    states = np.empty((total, 4 * nv))
    torques = np.empty((total, nv))
    times = np.empty(total)
    step_h = np.zeros(total)
    if x0 is None:
        th0 = theta_d[0]
        x = np.concatenate([ref.q_d[0], ref.qd_d[0], th0, thetad_d[0]])
    else:
        x = np.array(x0, dtype=float)
    row = 0
    for k, n in enumerate(grid.steps):
        h, base = grid.h[k], grid.start[k]
        for s in range(n):
            i = base + 2 * s
            k1, u1 = f(i, x)
            if row == 0:
                states[0], torques[0], times[0] = x, u1, grid.t[0]
            else:
                torques[row] = u1  # u at the logged state (the controller's output there, right-hand limit)
            k2, _ = f(i + 1, x + 0.5 * h * k1)
            k3, _ = f(i + 1, x + 0.5 * h * k2)
            k4, _ = f(i + 2, x + h * k3)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            row += 1
            states[row], times[row], step_h[row] = x, grid.t[i + 2], h
    torques[row] = f(grid.t.size - 1, x)[1]
    return Motion(
        t=times,
        q=states[:, :nv],
        qd=states[:, nv : 2 * nv],
        theta=states[:, 2 * nv : 3 * nv],
        thetad=states[:, 3 * nv :],
        u=torques,
        step=step_h,
    )


def _with_armature(model: pin.Model, B: FloatArray) -> pin.Model:
    rigid = pin.Model(model)
    rigid.armature = np.asarray(model.armature, dtype=float) + B
    return rigid


def energy(model: pin.Model, drives: DriveParameters, motion: Motion) -> FloatArray:
    """(S,) total energy [J]: link kinetic + gravity potential + motor kinetic ½ θ̇ᵀBθ̇ + spring ½ (θ−q)ᵀK(θ−q)."""
    data = model.createData()
    out = np.empty(motion.t.size)
    for r in range(motion.t.size):
        out[r] = pin.computeKineticEnergy(model, data, motion.q[r], motion.qd[r]) + pin.computePotentialEnergy(
            model, data, motion.q[r]
        )
    stretch = motion.theta - motion.q
    out += 0.5 * np.sum(drives.B * motion.thetad**2, axis=1) + 0.5 * np.sum(drives.K * stretch**2, axis=1)
    return out
