"""The elastic-joint simulation against independent references: its rigid limit, RK4's order, energy, the
analytic joint frequency, and two algorithms for the link dynamics. Steps and tolerances beside each assertion."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from loopkin.study import simulate as S  # noqa: N812 (short alias for a module used on every line)
from loopkin.study.evaluate import cached_arm, start_configuration
from loopkin.study.measures import distance_to_polyline, measure, step_rows
from loopkin.study.model import DriveParameters, MotorPD, default_drives
from loopkin.trajectory import plan_loop
from paper_corner import CORNER

# A fast instance of the paper's loop (R = 9 mm as in Table 1, v_max = 0.5 m/s: t_e = 0.41 s).
RADIUS, VMAX = 0.009, 0.5


@pytest.fixture(scope="module")
def setup():  # type: ignore[no-untyped-def]
    arm = cached_arm("anthropomorphic")
    plan = plan_loop(*CORNER, vmax=VMAX, radius=RADIUS)
    q0 = start_configuration(plan, arm)
    return arm, plan, q0, default_drives(arm, q0)


def _reference(plan, arm, h):  # type: ignore[no-untyped-def]
    grid = S.make_grid(plan.timing.t_e, S.acceleration_jumps(plan), h)
    return S.build_reference(plan, arm, grid)


def test_elastic_error_falls_as_one_over_stiffness(setup) -> None:  # type: ignore[no-untyped-def]
    """K → ∞ at fixed B and D: the largest path error falls as K⁻¹ (the transients after the acceleration jumps at
    T1/T2 have amplitude ∝ Δτ/K, the damping residual c² τ̈_d ∝ K⁻²). Stiffness ×1, ×4, ×16 with the stable step
    (h ≤ 0.1 ms, h ω_max ≤ 0.3); measured slopes -0.95 and -1.01: asserted within ±0.1 of -1."""
    arm, plan, q0, drives = setup
    errors = []
    for factor in (1.0, 4.0, 16.0):
        d = drives.scaled(factor)
        pd = MotorPD.bandwidth(d.B)
        ref = _reference(plan, arm, S.stable_step(arm, d, pd, q0, S.H_MAX))
        errors.append(measure(plan, arm, ref, S.simulate(ref, arm.model, d, pd)).path_max)
    slopes = np.diff(np.log(errors)) / math.log(4.0)
    np.testing.assert_allclose(slopes, -1.0, atol=0.1)
    assert errors[0] > 1e-5  # the default drives do leave a visible error (0.35 mm here)


def test_rigid_feedforward_alone_tracks_to_the_integrators_error(setup) -> None:  # type: ignore[no-untyped-def]
    """The exact rigid model (K = ∞, inertia M(q) + B) driven by u = τ_d + B q̈_d without feedback follows q_d to
    RK4's error: 1.5e-12 rad at h = 0.2 ms, 16× less at 0.1 ms (O(h⁴); asserted: ≤ 1e-11 rad and a ratio 12-20)."""
    arm, plan, _q0, drives = setup
    rigid = drives.scaled(math.inf)
    errors = []
    for h in (2e-4, 1e-4):
        ref = _reference(plan, arm, h)
        motion = S.simulate(ref, arm.model, rigid, MotorPD.off(3))
        errors.append(np.abs(motion.q - ref.q_d[step_rows(ref)]).max())
    assert errors[0] <= 1e-11
    assert 12.0 <= errors[0] / errors[1] <= 20.0


def test_elastic_feedforward_alone_tracks_until_the_first_jump(setup) -> None:  # type: ignore[no-untyped-def]
    """Elastic arm, D = 0, no feedback: θ_d = q_d + K⁻¹ τ_d with u_ff = B θ̈_d + τ_d is exact, so up to T1 (the
    first acceleration jump) the link follows q_d to the error of the finite-difference τ̇_d, τ̈_d (second order):
    1.8e-10 rad at h = 0.1 ms, 4.0× less at 0.05 ms (asserted: ≤ 1e-9 rad, ratio 3.5-4.5). After T1 it cannot."""
    arm, plan, _q0, drives = setup
    undamped = replace(drives, D=np.zeros(3))
    t1 = S.acceleration_jumps(plan)[0]
    errors = []
    for h in (1e-4, 5e-5):
        ref = _reference(plan, arm, h)
        motion = S.simulate(ref, arm.model, undamped, MotorPD.off(3))
        error = np.abs(motion.q - ref.q_d[step_rows(ref)])
        errors.append(error[motion.t <= t1].max())
    assert errors[0] <= 1e-9
    assert 3.5 <= errors[0] / errors[1] <= 4.5
    assert error[motion.t > t1].max() > 100 * errors[1]  # the jump is where the error comes from


def _free_reference(duration: float, h: float, nv: int) -> S.Reference:
    grid = S.make_grid(duration, np.array([]), h)
    z = np.zeros((grid.t.size, nv))
    return S.Reference(
        grid=grid, q_d=z, qd_d=z, qdd_d=z, tau_d=z, taud_d=z, taudd_d=z, tauddd_d=z, position=np.zeros((grid.t.size, 3))
    )


def test_free_undamped_arm_conserves_energy(setup) -> None:  # type: ignore[no-untyped-def]
    """u = 0, D = 0, springs pre-stretched by a few mrad, gravity on, 0.1 s: the total energy (link kinetic +
    gravity + motor kinetic + spring) drifts by 1.07e-6 J of 14.2 J at h = 0.1 ms. RK4's energy error on an
    oscillation is O(h⁵) over a fixed time (|R(iy)|² = 1 − y⁶/72 per step, y = hω), so halving h divides the drift
    by 2⁵ = 32 (measured 31.9 at each halving): asserted 32 ± 15 % over two halvings, drift ≤ 1e-7 of E."""
    arm, _, q0, drives = setup
    undamped = replace(drives, D=np.zeros(3))
    x0 = np.concatenate([q0, np.zeros(3), q0 + np.array([2e-3, -1e-3, 3e-3]), np.zeros(3)])
    drift = []
    for h in (1e-4, 5e-5, 2.5e-5):
        motion = S.simulate(_free_reference(0.1, h, 3), arm.model, undamped, MotorPD.off(3), x0=x0, forcing=False)
        energy = S.energy(arm.model, undamped, motion)
        drift.append(np.abs(energy - energy[0]).max())
        assert np.abs(motion.q - q0).max() > 0.01  # it did move (falls under gravity with the motors off)
    assert drift[0] <= 1e-7 * abs(energy[0])
    np.testing.assert_allclose(np.array(drift[:-1]) / np.array(drift[1:]), 32.0, rtol=0.15)


def _urdf_links(path: str) -> tuple[dict[str, ET.Element], dict[str, tuple[str, str, np.ndarray]]]:
    root = ET.parse(path).getroot()
    links = {link.get("name", ""): link for link in root.iter("link")}
    joints = {}
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        xyz = np.fromstring(origin.get("xyz", "0 0 0") if origin is not None else "0 0 0", sep=" ")
        parent, child = joint.find("parent"), joint.find("child")
        assert parent is not None and child is not None
        joints[joint.get("name", "")] = (parent.get("link", ""), child.get("link", ""), xyz)
    return links, joints


def _downstream(joints: dict[str, tuple[str, str, np.ndarray]], link: str) -> list[str]:
    out = [link]
    for parent, child, _ in joints.values():
        if parent == link:
            out += _downstream(joints, child)
    return out


def _oscillation_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Angular frequency [rad/s] from the zero crossings of x(t) (linear interpolation between samples)."""
    i = np.nonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)[0]
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    half_period = (crossings[-1] - crossings[0]) / (crossings.size - 1)
    return math.pi / half_period


@pytest.mark.parametrize(
    ("name", "joint", "locked"),
    [("scara", "theta1", ("theta2", "lambda3")), ("cartesian", "lambda1", ("lambda2", "lambda3"))],
)
def test_single_joint_oscillates_at_the_analytic_frequency(name: str, joint: str, locked: tuple[str, ...]) -> None:
    """One joint free, the others locked at q = 0 (Pinocchio's reduced model), D = 0, u = 0, spring stretched by
    1e-3: the stretch θ − q oscillates at ω = √(K (1/B + 1/I)). I from the URDF file itself (ElementTree, not
    Pinocchio): SCARA θ1 (vertical axis, joint and inertial rpy all zero) I = Σ izz + m (x² + y²) over the links it
    carries; Cartesian λ1 (vertical) I = Σ m of the links it carries (gravity only shifts the stretch's centre,
    by −g/(K/B + K/I)). 30 periods at h ω = 0.05: asserted to 1e-3 relative (the brief's bound)."""
    arm = cached_arm(name)
    links, joints = _urdf_links(str(arm.spec.urdf_path))
    carried = _downstream(joints, joints[joint][1])
    position = {joints[joint][1]: np.zeros(3)}
    for child in carried[1:]:
        for parent, c, xyz in joints.values():
            if c == child:
                position[child] = position[parent] + xyz
    inertia = 0.0
    for link in carried:
        inertial = links[link].find("inertial")
        if inertial is None:
            continue
        mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr]
        if joint.startswith("theta"):
            origin = inertial.find("origin")
            com = position[link] + np.fromstring(origin.get("xyz") if origin is not None else "0 0 0", sep=" ")
            inertia += float(inertial.find("inertia").get("izz")) + mass * (com[0] ** 2 + com[1] ** 2)  # type: ignore[union-attr]
        else:
            inertia += mass
    model = arm.model
    lock = [model.getJointId(j) for j in locked]
    reduced = pin.buildReducedModel(model, lock, np.zeros(model.nq))
    k, b = np.array([5e4 if joint.startswith("theta") else 7e7]), np.array([0.5 if joint.startswith("theta") else 20.0])
    drives = DriveParameters(K=k, D=np.zeros(1), B=b)
    omega = math.sqrt(k[0] * (1.0 / b[0] + 1.0 / inertia))
    h = 0.05 / omega
    x0 = np.array([0.0, 0.0, 1e-3, 0.0])
    motion = S.simulate(
        _free_reference(30 * 2 * math.pi / omega, h, 1), reduced, drives, MotorPD.off(1), x0=x0, forcing=False
    )
    stretch = (motion.theta - motion.q)[:, 0]
    gravity = float(-reduced.gravity.linear @ np.array([0.0, 0.0, 1.0])) if not joint.startswith("theta") else 0.0
    centre = -gravity / (k[0] / b[0] + k[0] / inertia)
    np.testing.assert_allclose(_oscillation_frequency(motion.t, stretch - centre), omega, rtol=1e-3)


def test_aba_and_crba_agree_on_the_trajectory(setup) -> None:  # type: ignore[no-untyped-def]
    """The closed loop on the paper's loop (default drives, PD 20 Hz, h = 0.1 ms) integrated with q̈ from ABA and
    from CRBA + nonlinear effects + a linear solve: states agree to 1e-10 (measured 6e-15)."""
    arm, plan, _q0, drives = setup
    pd = MotorPD.bandwidth(drives.B)
    ref = _reference(plan, arm, 1e-4)
    a = S.simulate(ref, arm.model, drives, pd, dynamics="aba")
    c = S.simulate(ref, arm.model, drives, pd, dynamics="crba")
    for name in ("q", "qd", "theta", "thetad", "u"):
        np.testing.assert_allclose(getattr(a, name), getattr(c, name), rtol=0, atol=1e-10)


def test_distance_to_polyline_against_a_circle() -> None:
    """Points off a circle of radius 9 mm sampled every 12.5 µm: the distance equals | |p − O| − R | to the polyline's
    chord error s²/(8R) = 2.2e-9 m (asserted 3e-9 m)."""
    R, s = 0.009, 12.5e-6
    phi = np.arange(0.0, 2 * math.pi, s / R)
    circle = np.stack([R * np.cos(phi), R * np.sin(phi), np.zeros_like(phi)], axis=1)
    rng = np.random.default_rng(1)
    angles = rng.uniform(0, 2 * math.pi, 200)
    radii = R + rng.uniform(-1e-3, 1e-3, 200)
    heights = rng.uniform(-1e-4, 1e-4, 200)
    points = np.stack([radii * np.cos(angles), radii * np.sin(angles), heights], axis=1)
    expected = np.hypot(radii - R, heights)
    np.testing.assert_allclose(distance_to_polyline(points, circle), expected, atol=3e-9)
